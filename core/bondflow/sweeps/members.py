"""From a :class:`~.spec.SweepSpec` and a scene to the members of a sweep, every value checked.

The scene is compiled once per structural variant (:class:`VariantModel`): once for the scene, once
more for each ``[sweep.variants]`` entry (another set of effects), once for each distinct value of a
varied path that the compiled model cannot set (a parameter of a registered word model such as a
beam's, which its elements take: each value builds the model anew), and, for a model compiled with
``eliminate=True``, once for each member whose values take away a pivot that the elimination chose
from the values at compile time (:class:`bondflow.compile.eliminate.PivotError`). Every other member
only sets parameters (:meth:`CompiledDAE.set_param`) and initial values.

Each varied path is resolved against the compiled model (:class:`Target`): a parameter, an initial value
of a state, or structural. Every value of every member is converted to SI in the target's unit and
checked against the parameter's declared bounds here, before anything runs; an error names the scene
line (or the command-line option) that gave the value and, for a list or range, which value. A random draw
outside the bounds (a normal distribution's tail below zero) is not an error: its member is recorded as
failed, with the value and the bounds, and not run.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..components import ModelError, did_you_mean
from ..dae import DIFFERENTIAL
from ..units import UnitError, fill_placeholders, simplify_unit, to_si
from .spec import SweepError, SweepSpec, Vary, Where

__all__ = ["Target", "VariantModel", "Member", "SweepPlan", "plan_sweep", "sample_unit_cube"]


@dataclass
class Target:
    """What a varied path sets: ``kind`` "param" (a parameter of the compiled model), "initial" (the initial
    value of a state: y0[index] = sign * value) or "structural" (the model is built again for each value);
    ``unit``: its SI unit; ``nominal``: the scene's value (SI; None for structural)."""

    path: str
    kind: str
    unit: str = ""
    decl: Any = None
    where_in_model: str = ""
    index: int = -1
    sign: int = 1
    nominal: float | None = None

    def si(self, value: Any, where: Where, which: str) -> float:
        """``value`` in SI, checked (units, finiteness, bounds); an error at ``where`` says ``which`` value."""
        try:
            si = to_si(value, self.unit, f"{self.path}")
        except UnitError as exc:
            raise where.error(f"{which}{_shown(value)}: {str(exc).split(': ', 1)[-1]}") from None
        if self.decl is not None:
            try:
                self.decl.check(si, self.where_in_model, simplify_unit(self.unit), value)
            except ModelError as exc:
                raise where.error(f"{which}{_shown(value)}: {exc}") from None
        elif not math.isfinite(si):
            raise where.error(f"{which}{_shown(value)}: an initial value must be finite, got {si}")
        return si


def _shown(value: Any) -> str:
    return f" ({value:~P})" if hasattr(value, "units") else f" ({value!r})"


def resolve_target(dae: Any, built: Any, path: str, where: Where) -> Target:
    """The :class:`Target` of ``path`` in the compiled ``dae`` (a ReducedDAE's full model for parameters)."""
    full = getattr(dae, "full", dae)
    try:
        g, i, j = full._param_slot(path)
    except KeyError:
        pass
    else:
        comp = full.leaves[g.leaves[j]]
        decl = next(p for p in comp.active_parameters() if p.name == g.kernel.params[i])
        unit = fill_placeholders(decl.unit, {name: (ds[j].effort_units[0], ds[j].flow_units[0])
                                             for name, ds in g.port_domains.items()})
        return Target(path, "param", unit, decl, full.paths[g.leaves[j]], nominal=float(g.P[i, j]))
    from ..components import Component

    comp_path, _, key = path.rpartition(".")
    comp = built.leaves.get(comp_path) if built is not None else None
    if comp is not None and not isinstance(comp, Component):
        # a registered word model (a Model that builds its parts from its arguments: a beam's E goes to each
        # element): each value is built anew; the build checks the value
        return Target(path, "structural")
    if comp is not None and key in {s.name for s in comp.active_states()}:
        try:
            idx, sign = dae.lookup(path)
        except KeyError:
            idx = -1
        if idx >= 0 and int(dae.kinds[idx]) == DIFFERENTIAL:
            return Target(path, "initial", dae.units[idx], None, path, idx, int(sign),
                          float(sign * dae.y0[idx]))
    if comp is not None and key in comp.settable():
        return Target(path, "structural")
    if comp is None and built is not None and comp_path in built.types:
        raise where.error(f"{comp_path!r} is a word-model instance ({built.types[comp_path]}); vary a parameter of "
                          f"a component inside it (its parameters are set on the instance)")
    options = sorted({f"{full.paths[leaf]}.{p}" for g in full.groups for leaf in g.leaves for p in g.kernel.params})
    if comp is None:
        raise where.error(f"no component {comp_path!r} in the scene"
                          f"{did_you_mean(comp_path, built.leaves if built else [])}")
    raise where.error(f"component {comp_path!r} has no parameter or state {key!r}"
                      f"{did_you_mean(key, sorted(comp.settable()))}; its parameters and states are "
                      f"{', '.join(sorted(comp.settable())) or 'none'}" + ("" if options else ""))


@dataclass
class VariantModel:
    """One compiled structural variant: ``key`` (variant name, structural values), its compiled ``dae``, the
    scene ``spec`` it was built from and ``built``."""

    key: tuple[Any, ...]
    name: str | None
    dae: Any
    spec: Any
    built: Any
    on: list[str] = field(default_factory=list)
    off: list[str] = field(default_factory=list)
    structural: dict[str, Any] = field(default_factory=dict)


@dataclass
class Member:
    """One member: its ``index``, the ``key`` of its variant, its ``values`` (path -> SI float, or the value
    as given for a structural path), ``coords`` (its place in the sweep: per grid axis the value's index,
    ``sample`` for random samples) and ``sha`` (the hash of the scene and its inputs: a resumed sweep
    reuses a member whose outputs are complete under the same hash)."""

    index: int
    key: tuple[Any, ...]
    variant: str | None
    values: dict[str, Any]
    coords: dict[str, int]
    sha: str = ""
    #: why the member is not run (a random draw outside its parameter's bounds), or ""
    invalid: str = ""


@dataclass
class SweepPlan:
    """The members and everything they share: ``variants`` by key, ``targets`` (path -> Target, of the base
    variant), ``axes`` (the grid's dimensions: name -> the values' labels), ``random`` (the sampled
    paths), ``members``."""

    spec: SweepSpec
    variants: dict[tuple[Any, ...], VariantModel]
    targets: dict[str, Target]
    axes: dict[str, list[Any]]
    random: list[str]
    members: list[Member]
    compiles: int = 0
    #: the members' end time [s] (set with the solver settings)
    t_end: float | None = None


def sample_unit_cube(n: int, d: int, sampling: str, seed: int | None) -> np.ndarray:
    """n points of the unit cube (n, d): numpy's PCG64 (``random``), a Latin hypercube (``lhs``,
    :class:`scipy.stats.qmc.LatinHypercube`) or a scrambled Sobol sequence (``sobol``,
    :class:`scipy.stats.qmc.Sobol`; best at powers of two), each from ``seed``. Points on the cube's faces
    are moved inside by 1e-12 so that an inverse CDF stays finite."""
    if sampling == "random":
        u = np.random.default_rng(seed).random((n, d))
    else:
        from scipy.stats import qmc

        if sampling == "lhs":
            u = qmc.LatinHypercube(d=d, seed=seed).random(n)
        else:
            import warnings

            with warnings.catch_warnings():  # (the balance warning for n not a power of two: documented)
                warnings.simplefilter("ignore")
                u = qmc.Sobol(d=d, scramble=True, seed=seed).random(n)
    return np.clip(u, 1e-12, 1 - 1e-12)


def _draw(v: Vary, target: Target, u: np.ndarray) -> list[float]:
    """The SI values of v's distribution at the unit-cube coordinates u (n,) (the normal inverse CDF is
    scipy.special.ndtri, scipy.stats.norm.ppf's own, without importing scipy.stats)."""
    from scipy.special import ndtri

    r = v.random
    where = v.where
    if r.dist == "uniform" and r.low is not None:
        lo, hi = target.si(r.low, where, "the low end"), target.si(r.high, where, "the high end")
        return (lo + (hi - lo) * u).tolist()
    center = target.nominal if r.center is None else target.si(r.center, where, "the centre")
    if center is None:
        raise where.error("a structural parameter cannot be sampled at random (each sample would be compiled "
                          "anew); give it a list of values")
    if r.relative:
        spread = r.spread * abs(center)
    else:
        try:
            spread = to_si(r.spread, target.unit, target.path)
        except UnitError as exc:
            raise where.error(f"the spread: {str(exc).split(': ', 1)[-1]}") from None
    if r.dist == "uniform":
        return (center + spread * (2 * u - 1)).tolist()
    if r.dist == "normal":
        return (center + spread * ndtri(u)).tolist()
    if not center > 0:
        raise where.error(f"lognormal needs a positive centre, got {center}")
    return (center * np.exp(r.spread * ndtri(u))).tolist()


def member_sha(scene_info: dict[str, Any], variant: VariantModel, values: dict[str, Any]) -> str:
    """The hash of what decides a member's outputs: the scene and its overrides, the sweep's outputs, the
    variant, and the member's values."""
    data = {**scene_info, "variant": [variant.name, variant.on, variant.off],
            "values": {k: repr(v) for k, v in sorted(values.items())}}
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()


def plan_sweep(scene: Any, spec: SweepSpec, scene_info: dict[str, Any], base_dae: Any = None,
               compiles: int = 0) -> SweepPlan:
    """Compile the variants, resolve the targets, make every member and check every value (module docstring).
    ``scene_info``: what the members' hashes take besides their values (scene text, overrides, outputs);
    ``base_dae``: the scene's own compiled model (default ``scene.dae``; with elimination, the reduced one),
    ``compiles``: how many compiles that took. Raises :class:`~.spec.SweepError` (a SceneError) naming the line
    or option."""
    from ..scenes import Scene
    from ..scenes.schema import SceneError

    def compile_variant(name: str | None, on: list[str], off: list[str], structural: dict[str, Any],
                        where: Where | None) -> VariantModel:
        nonlocal compiles
        if name is None and not structural:
            return VariantModel((None, ()), None, base_dae if base_dae is not None else scene.dae, scene.spec,
                                scene.built)
        s2 = copy.copy(scene.spec)
        s2.effects_on = list(scene.spec.effects_on) + [(e, ("sweep", "variants", name, "on", i))
                                                       for i, e in enumerate(on)]
        s2.effects_off = list(scene.spec.effects_off) + [(e, ("sweep", "variants", name, "off", i))
                                                         for i, e in enumerate(off)]
        s2.parameters = dict(scene.spec.parameters)
        s2.components = dict(scene.spec.components)
        for path, value in structural.items():
            comp_path, _, key = path.rpartition(".")
            if comp_path in s2.components:  # (a component of the scene itself: its entry takes the value)
                entry = copy.copy(s2.components[comp_path])
                entry.values = {**entry.values, key: value}
                s2.components[comp_path] = entry
            else:
                s2.parameters[path] = (value, ("--set",))
        vs = Scene(s2)
        try:
            vs.compile(eliminate=spec.eliminate)
        except SceneError as exc:
            if where is None:
                raise
            raise where.error(exc.message) from None
        compiles += 1
        return VariantModel((name, tuple(sorted((k, repr(v)) for k, v in structural.items()))), name, vs.dae,
                            vs.spec, vs.built, list(on), list(off), dict(structural))

    base = compile_variant(None, [], [], {}, None)
    variants = {base.key: base}
    variant_defs = [(v.name, v.on, v.off, v.where) for v in spec.variants] or [(None, [], [], None)]
    for name, on, off, where in variant_defs:
        if name is not None:
            vm = compile_variant(name, on, off, {}, where)
            variants[vm.key] = vm
    targets = {v.path: resolve_target(base.dae, base.built, v.path, v.where) for v in spec.vary}
    seen: dict[str, Where] = {}
    for v in spec.vary:
        if v.path in seen:
            raise v.where.error(f"{v.path!r} is varied twice (first by {seen[v.path].label})")
        seen[v.path] = v.where
    listed = [v for v in spec.vary if v.kind != "random"]
    randoms = [v for v in spec.vary if v.kind == "random"]
    # the listed values in SI (structural ones as given), each checked
    axis_values: dict[str, list[Any]] = {}
    for v in listed:
        t = targets[v.path]
        vals = []
        for i, x in enumerate(v.values):
            which = f"value {i + 1} of {len(v.values)}" if len(v.values) > 1 else "the value"
            vals.append(x if t.kind == "structural" else t.si(x, v.where, which))
        axis_values[v.path] = vals
    if spec.mode == "zip" and randoms and listed:
        raise spec.where_mode.error("zip does not mix with random values; use mode = \"grid\" (each sample at "
                                    "every point) or give the zipped values alone")
    if spec.mode == "zip" and listed:
        lengths = {v.path: len(v.values) for v in listed}
        if len(set(lengths.values())) > 1:
            raise spec.where_mode.error("zip takes the i-th value of each varied path, so they need as many values "
                                        "each; got " + ", ".join(f"{p}: {n}" for p, n in lengths.items()))
        points = [tuple(range_i for _ in listed) for range_i in range(next(iter(lengths.values())))]
    else:
        points = list(itertools.product(*[range(len(axis_values[v.path])) for v in listed])) if listed else [()]
    # random samples
    samples: list[dict[str, float]] = [{}]
    invalid: dict[int, str] = {}
    if randoms:
        if spec.samples is None:
            raise randoms[0].where.error("random values need a number of samples ([sweep] samples = N or "
                                         "--samples N)")
        u = sample_unit_cube(spec.samples, len(randoms), spec.sampling, spec.seed)
        drawn = {}
        for k, v in enumerate(randoms):
            t = targets[v.path]
            values = _draw(v, t, u[:, k])
            for i, x in enumerate(values):
                try:  # (a normal draw may leave the bounds: that sample is recorded as failed, not run)
                    t.si(x, v.where, f"sample {i + 1} of {len(values)}")
                except SweepError as exc:
                    invalid.setdefault(i, f"not run: {exc.message}")
            drawn[v.path] = values
        samples = [{p: drawn[p][i] for p in drawn} for i in range(spec.samples)]
    elif spec.samples is not None and spec.samples > 1:
        raise spec.where_samples.error("samples is given but no path has a distribution (e.g. 'normal 5 %')")
    members: list[Member] = []
    for name, _, _, _ in variant_defs:
        vkey_base = next(k for k, vm in variants.items() if vm.name == name and not vm.structural)
        for pi, point in enumerate(points):
            for si, sample in enumerate(samples):
                values: dict[str, Any] = {}
                coords: dict[str, int] = {}
                for v, idx in zip(listed, point):
                    values[v.path] = axis_values[v.path][idx]
                    coords[v.path] = idx
                values.update(sample)
                if randoms:
                    coords["sample"] = si
                elif spec.mode == "zip" and listed:
                    coords = {"point": pi}
                structural = {p: x for p, x in values.items() if targets[p].kind == "structural"}
                key = vkey_base
                if structural:
                    vm0 = variants[vkey_base]
                    skey = (name, tuple(sorted((k, repr(x)) for k, x in structural.items())))
                    if skey not in variants:
                        where = next(v.where for v in listed if v.path in structural)
                        variants[skey] = compile_variant(name, vm0.on, vm0.off, structural, where)
                    key = skey
                members.append(Member(len(members), key, name, values, coords,
                                      invalid=invalid.get(si, "") if randoms else ""))
    # a model compiled with elimination: members whose values take away a pivot get their own compile
    if spec.eliminate:
        from ..compile.eliminate import PivotError

        for m in members:
            vm = variants[m.key]
            dae = vm.dae
            if not hasattr(dae, "full"):
                continue
            params = {p: x for p, x in m.values.items() if targets[p].kind == "param"}
            saved = {p: dae.param(p) for p in params}
            try:
                for p, x in params.items():
                    dae.set_param(p, x)
            except PivotError:
                pkey = (*m.key, ("pivots", tuple(sorted((k, repr(x)) for k, x in params.items()))))
                if pkey not in variants:
                    where = next(v.where for v in spec.vary if v.path in params)
                    vm2 = compile_variant(vm.name, vm.on, vm.off, {**vm.structural, **params}, where)
                    vm2.key = pkey
                    variants[pkey] = vm2
                m.key = pkey
            finally:
                for p, x in saved.items():
                    dae.set_param(p, x)
    for m in members:
        m.sha = member_sha(scene_info, variants[m.key], m.values)
    axes: dict[str, list[Any]] = {}
    if len(variant_defs) > 1:
        axes["variant"] = [n for n, *_ in variant_defs]
    if spec.mode == "grid":
        for v in listed:
            axes[v.path] = axis_values[v.path]
    return SweepPlan(spec, variants, targets, axes, [v.path for v in randoms], members, compiles)
