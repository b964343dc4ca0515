"""Checks for component and plugin authors (the contract-test kit).

One call checks every component of a plugin::

    from bondflow.testing import check_plugin
    def test_contract():
        check_plugin("bondflow-heatlab")     # raises ContractError listing every failure

or a list of classes / configured instances: ``check_components([HeatCapacity, Conductor(G=2.0)])``.
For each component, and for its default effects, each single effect and all effects together:

1. **declarations**: every power port names a known domain (or is generic); every signal, parameter,
   state and variable unit parses in the one pint registry (placeholders ``{p.e}``/``{p.f}`` filled
   with the port's domain, generic ports with ``domain=``); a parameter has a default or, if it is
   required (``default=None``), a ``doc``; defaults are finite numbers inside the parameter's
   ``bounds`` (:class:`bondflow.components.Bounds`); every ``effect=`` tag and every default effect is
   one the component offers.
2. **balance**: the equations are as many as the unknowns (one per power-port pair, signal output,
   state, variable), use only declared symbols, and are independent: the Jacobian of the residuals
   with respect to all local unknowns and state derivatives has full row rank at random points.
3. **Jacobian**: the symbolic partial derivatives the kernel is built from equal central finite
   differences of the residual at random points (relative tolerance ``jac_rtol``), and every nonzero
   finite difference lies in the kernel's sparsity pattern.
4. **energy bookkeeping** (the protocol): a component may define ``energy(self, s)`` — the stored
   energy [J] as a sympy expression of its states (and parameters, t) — and ``dissipation(self, s)``
   — the power it turns into heat or loses [W], an expression of any local unknowns. Both use the
   same ``s`` as :meth:`~bondflow.Component.equations`; leave one out if it is zero. The check draws
   random points and projects them (minimum-norm Newton) onto the manifold where all residuals
   vanish — the points every trajectory passes through — and asserts there that

       d/dt energy + dissipation = sum over power ports of e . f     (power in)

   with d/dt energy = sum_x dE/dx * x' + dE/dt. This holds pointwise along every solution, so it is a
   stronger check than an integral over one run; sources and sensors that exchange power with the
   outside world declare neither and the check is skipped for them (reported as "not declared").
   Instead of methods, ``energy={"Name": (energy_fn, dissipation_fn)}`` may give the two for a
   component you cannot edit (``fn(component, s)``; None for zero, so ``(None, None)`` declares a
   power-conserving element such as a transformer).
5. **dimensions**: every equation is dimensionally homogeneous, given the declared units of the
   parameters, states, variables, signals and port variables (:mod:`bondflow.dimensions`, with pint):
   the terms of every sum agree, the argument of exp, log, sin, ... is dimensionless; each power port's
   effort times flow is a power; ``energy()`` is in J and ``dissipation()`` in W. A failure names the
   equation and the two dimensions that disagree, each also as a unit.
6. **docstring**: the class docstring has the sections ``Ports``, ``Parameters``, ``States``,
   ``Effects`` and ``Equations`` (a line starting with the section name and a colon, or the name alone
   on its line, numpy-style).

Every failure of every component and configuration is collected, and reported together: as a
:class:`ContractError` listing them all, or, with ``raise_on_failure=False``, in the returned
:class:`ContractReport`. :func:`check_plugin` adds the plugin's own problems (a load failure, an
undeclared API range, an entry point that names nothing) as findings of the plugin. The checkers hide
their own frames from pytest's tracebacks (``__tracebackhide__``), so a failing test shows the author's
line.

A registered word model (a :class:`bondflow.Model` subclass) is built with its defaults and its
docstring checked for ``Ports`` and ``Parameters``; its parts are components checked on their own.

The older helpers ``finite_difference_jacobians`` / ``jacobian_error`` compare a whole DAE's
Jacobians with finite differences.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any
from collections.abc import Callable, Iterable, Mapping

import numpy as np
import sympy

__all__ = ["check_components", "check_plugin", "entry_point_problems", "ContractReport", "ContractError", "Finding",
           "finite_difference_jacobians", "jacobian_error", "DOC_SECTIONS", "CHECKS"]

#: the checks, in the order each configuration goes through them (besides "construct"; a plugin's own
#: findings are "load" and "plugin")
CHECKS = ("declarations", "balance", "jacobian", "energy", "dimensions", "docstring")

DOC_SECTIONS = ("Ports", "Parameters", "States", "Effects", "Equations")


# ----- whole-DAE helpers ------------------------------------------------------------------------
def finite_difference_jacobians(dae, t: float, y: np.ndarray, yp: np.ndarray, h: float = 1e-6
                                ) -> tuple[np.ndarray, np.ndarray]:
    """Central-difference dF/dy and dF/dy' (dense, (n, n)); step h relative to |y| + 1."""
    n = dae.n
    jy, jyp = np.zeros((n, n)), np.zeros((n, n))
    for j in range(n):
        for target, arr in ((jy, y), (jyp, yp)):
            d = h * (1.0 + abs(arr[j]))
            up, dn = arr.copy(), arr.copy()
            up[j] += d
            dn[j] -= d
            if arr is y:
                target[:, j] = (dae.residual(t, up, yp) - dae.residual(t, dn, yp)) / (2 * d)
            else:
                target[:, j] = (dae.residual(t, y, up) - dae.residual(t, y, dn)) / (2 * d)
    return jy, jyp


def jacobian_error(dae, t: float, y: np.ndarray, yp: np.ndarray) -> float:
    """Largest absolute difference between the DAE's Jacobians and finite differences."""
    fy, fyp = finite_difference_jacobians(dae, t, y, yp)
    jy, jyp = dae.jacobians(t, y, yp)
    return float(max(np.abs(jy.toarray() - fy).max(initial=0.0), np.abs(jyp.toarray() - fyp).max(initial=0.0)))


# ----- report -----------------------------------------------------------------------------------
@dataclass
class Finding:
    """One check of one component configuration: ``status`` is "ok", "fail" or "skip"."""

    component: str
    check: str
    status: str
    message: str = ""


class ContractError(AssertionError):
    """Raised by the checks when a component breaks the contract; the message lists every failure."""


@dataclass
class ContractReport:
    """All findings; ``ok`` is True when nothing failed. ``str()`` is a readable table."""

    findings: list[Finding] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failures

    @property
    def failures(self) -> list[Finding]:
        return [f for f in self.findings if f.status == "fail"]

    def components(self) -> list[str]:
        """The labels of the component configurations checked, in order (not the plugin's own findings)."""
        return list(dict.fromkeys(f.component for f in self.findings if f.check not in ("load", "plugin")))

    def status(self, component: str, check: str) -> set[str]:
        """The statuses of ``check`` over the configurations of ``component`` (prefix match on the name)."""
        return {f.status for f in self.findings if f.check == check
                and (f.component == component or f.component.startswith(component + "["))}

    def __str__(self) -> str:
        lines = []
        for f in self.findings:
            if f.status != "ok":
                lines.append(f"{f.status.upper():4} {f.component}: {f.check}: {f.message}")
        n_fail = len(self.failures)
        head = (f"contract: {len(self.components())} component configurations, "
                f"{len(self.findings)} checks, {n_fail} failed")
        return "\n".join([head, *lines])


# ----- preparing a component ---------------------------------------------------------------------
def _effect_sets(cls: type) -> list[tuple[str, ...] | None]:
    """None (defaults), each single effect, and all effects together (no duplicates)."""
    sets: list[tuple[str, ...] | None] = [None]
    effs = tuple(cls.offered_effects() if hasattr(cls, "offered_effects") else cls.effects)
    seen = {tuple(sorted(cls.default_effects))}
    for cand in [*((e,) for e in effs), effs, ()]:
        key = tuple(sorted(cand))
        if key not in seen:
            seen.add(key)
            sets.append(cand)
    return sets


def _generic_ports(cls: type) -> bool:
    from .ports import Power

    return any(isinstance(p, Power) and p.domain is None for p in cls.ports)


def _instances(label: str, item: Any, domain: str) -> list[tuple[str, Any] | tuple[str, Exception]]:
    """Configured instances to check: an instance as given, or a class under each effect set."""
    from .components import Component

    if isinstance(item, Component):
        return [(label, item)]
    out = []
    for effs in _effect_sets(item):
        tag = label if effs is None else f"{label}[{','.join(effs) or 'no effects'}]"
        kw: dict[str, Any] = {}
        if _generic_ports(item):
            kw["domain"] = domain
        # required parameters get a value of the right dimension so the instance can be built
        try:
            out.append((tag, item(effects=effs, **kw) if effs is not None else item(**kw)))
        except Exception as exc:  # reported as a finding
            out.append((tag, exc))
    return out


def _port_units(comp: Any, domain: str) -> tuple[dict[str, tuple[str, str]], list[str]]:
    from .ports import DOMAINS, Power

    units, errors = {}, []
    for p in comp.port_specs():
        if isinstance(p, Power):
            d = DOMAINS.get(p.domain or domain)
            if d is None:
                errors.append(f"port {p.name!r}: unknown domain {p.domain!r}; known: {sorted(DOMAINS)}")
            elif d.size == 1:
                units[p.name] = (d.effort_units[0], d.flow_units[0])
    return units, errors


# ----- the checks --------------------------------------------------------------------------------
def _check_declarations(cls: type, comp: Any, domain: str) -> list[str]:
    from .components import Param
    from .ports import Power, Signal
    from .units import fill_placeholders, parse_unit

    problems: list[str] = []
    units, errs = _port_units(comp, domain)
    problems += errs
    for p in comp.port_specs():
        if isinstance(p, Signal):
            if p.direction not in ("in", "out"):
                problems.append(f"signal {p.name!r}: direction must be 'in' or 'out', got {p.direction!r}")
            filled = fill_placeholders(p.unit, units)
            try:
                if "{" in filled:
                    raise ValueError("it names a port that does not exist or is not scalar")
                parse_unit(filled)
            except Exception as exc:
                problems.append(f"signal {p.name!r}: unit {p.unit!r} does not parse: {exc}")
        elif not isinstance(p, Power):
            problems.append(f"port {p!r} is neither Power nor Signal")
    decls = [("parameter", d) for d in cls.parameters] + [("state", d) for d in cls.states] \
        + [("variable", d) for d in cls.variables]
    for kind, d in decls:
        filled = fill_placeholders(d.unit, units)
        if "{" in filled:
            problems.append(f"{kind} {d.name!r}: unit {d.unit!r} names a port that does not exist or is not "
                            f"scalar")
        else:
            try:
                parse_unit(filled)
            except Exception as exc:
                problems.append(f"{kind} {d.name!r}: unit {d.unit!r} does not parse: {exc}")
        eff = getattr(d, "effect", None)
        if eff is not None and eff not in cls.effects:
            problems.append(f"{kind} {d.name!r} is tagged with effect {eff!r}, which is not in effects "
                            f"{sorted(cls.effects)}")
        if isinstance(d, Param):
            if d.default is None and not d.doc:
                problems.append(f"parameter {d.name!r} has no default and no doc saying what to give")
            elif d.default is not None and not (isinstance(d.default, (int, float)) and math.isfinite(d.default)):
                problems.append(f"parameter {d.name!r}: default {d.default!r} is not a finite SI number")
            elif d.default is not None and d.bounds is not None and not d.bounds.contains(float(d.default)):
                problems.append(f"parameter {d.name!r}: default {d.default!r} lies outside its bounds "
                                f"({d.bounds.describe(d.name)})")
    for e in cls.default_effects:
        if e not in cls.effects:
            problems.append(f"default effect {e!r} is not among the effects {sorted(cls.effects)}")
    return problems


def _sizes(comp: Any) -> tuple[int, ...]:
    from .ports import DOMAINS, Power

    return tuple(DOMAINS[p.domain].size if isinstance(p, Power) and p.domain in DOMAINS else 1
                 for p in comp.port_specs())


def _kernel(comp: Any):
    from .compile.kernels import Kernel

    sizes = _sizes(comp)
    return Kernel(comp, sizes), sizes


def _random_inputs(k: Any, comp: Any, rng: np.random.Generator, n: int):
    params = {p.name: p for p in comp.active_parameters()}
    rows = []
    for name in k.params:
        given = comp.values.get(name)
        base = given if isinstance(given, (int, float)) else getattr(params.get(name), "default", None)
        if isinstance(base, (int, float)) and base != 0:
            rows.append(base * rng.uniform(0.5, 2.0, n))
        else:
            rows.append(rng.uniform(0.5, 2.0, n))
    P = k.prepare(np.array(rows).reshape(len(k.params), n))  # with the derived parameters the calls take
    M = np.array([[comp.values.get(m.name, m.initial)] * n for m in comp.modes], dtype=float).reshape(-1, n)
    V = rng.normal(0.0, 1.0, (len(k.local), n))
    D = rng.normal(0.0, 1.0, (len(k.state_local), n))
    t = float(rng.uniform(0.1, 2.0))
    return t, V, D, P, M


def _dense_jac(k: Any, t, V, D, P, M, n):
    """Dense (n_eq, m + k, N) Jacobian from the kernel's symbolic derivatives."""
    vals = k.jacobian(t, V, D, P, M, n)
    m, ns = len(k.local), len(k.state_local)
    J = np.zeros((k.n_eq, m + ns, n))
    for idx, (i, j) in enumerate(k.jac_y):
        J[i, j] += vals[idx]
    state_pos = {loc: s for s, loc in enumerate(k.state_local)}
    for idx, (i, j) in enumerate(k.jac_yp):
        J[i, m + state_pos[j]] += vals[len(k.jac_y) + idx]
    return J


def _fd_jac(k: Any, t, V, D, P, M, n, h=1e-6):
    """Central, forward and backward differences, each (n_eq, m + k, N)."""
    m, ns = len(k.local), len(k.state_local)
    central, forward, backward = (np.zeros((k.n_eq, m + ns, n)) for _ in range(3))
    r0 = k.residual(t, V, D, P, M, n)
    for j in range(m + ns):
        arr, jj = (V, j) if j < m else (D, j - m)
        step = h * (1.0 + np.abs(arr[jj]))
        up, dn = arr.copy(), arr.copy()
        up[jj] += step
        dn[jj] -= step
        if j < m:
            r_up, r_dn = k.residual(t, up, D, P, M, n), k.residual(t, dn, D, P, M, n)
        else:
            r_up, r_dn = k.residual(t, V, up, P, M, n), k.residual(t, V, dn, P, M, n)
        central[:, j, :] = (r_up - r_dn) / (2 * step)
        forward[:, j, :] = (r_up - r0) / step
        backward[:, j, :] = (r0 - r_dn) / step
    return central, forward, backward


def _check_jacobian(k: Any, data, rtol: float) -> tuple[list[str], np.ndarray]:
    t, V, D, P, M = data
    n = V.shape[1]
    with np.errstate(all="ignore"):
        J = _dense_jac(k, t, V, D, P, M, n)
        F, Fu, Fd = _fd_jac(k, t, V, D, P, M, n)
    problems = []
    ok = np.isfinite(J).all(axis=(0, 1)) & np.isfinite(F).all(axis=(0, 1))
    if not ok.any():
        return ["the residual or its Jacobian is not finite at any of the random points"], J
    Jc = J[..., ok]
    # relative to the entry, with a floor from the size of its row (finite differences of an entry that is
    # zero still carry round-off from the rest of the equation)
    row = np.abs(Jc).max(axis=1, keepdims=True)

    def rel(Fx):
        return np.abs(Jc - Fx) / (np.maximum(np.abs(Jc), np.abs(Fx)) + 1e-2 * row + 1e-12)

    Fc = F[..., ok]
    err = rel(Fc)
    # on a kink of the law (a clamp, a branch's edge) the central difference averages the two sides; the
    # symbolic derivative is then one side's, which a one-sided difference checks (to its coarser accuracy)
    # (a kink: the two sides differ by far more than their truncation error)
    Fu, Fd = Fu[..., ok], Fd[..., ok]
    with np.errstate(invalid="ignore"):
        kink = np.abs(Fu - Fd) / (np.maximum(np.abs(Fu), np.abs(Fd)) + 1e-2 * row + 1e-12) > 1e-3
        one_sided = np.fmin(rel(Fu), rel(Fd))
    err = np.where(kink & (err > rtol) & (one_sided <= 100 * rtol), 0.0, err)
    worst = np.unravel_index(int(np.argmax(err)), err.shape)
    if err[worst] > rtol:
        i, j, _ = worst
        names = [lv.name for lv in k.local] + [f"der({k.local[s].name})" for s in k.state_local]
        problems.append(f"d(equation {i + 1})/d({names[j]}): symbolic {Jc[worst]:.6g}, finite difference "
                        f"{Fc[worst]:.6g} (relative error {err[worst]:.2g} > {rtol:g}); equation: "
                        f"{k.equations[i]}")
    return problems, J


def _check_rank(k: Any, J: np.ndarray) -> list[str]:
    ok = np.isfinite(J).all(axis=(0, 1))
    if k.n_eq == 0 or not ok.any():
        return []
    ranks = [np.linalg.matrix_rank(J[..., c]) for c in np.flatnonzero(ok)]
    if max(ranks) < k.n_eq:
        return [f"the {k.n_eq} equations are not independent: the Jacobian with respect to the local unknowns "
                f"and state derivatives has rank {max(ranks)} at random points; equations: {list(k.equations)}"]
    return []


def _project(k: Any, data, iters: int = 50):
    """Minimum-norm Newton onto {residual = 0}, per point; returns V, D and a mask of converged points."""
    t, V, D, P, M = data
    V, D = V.copy(), D.copy()
    n, m = V.shape[1], V.shape[0]
    conv = np.zeros(n, dtype=bool)
    with np.errstate(all="ignore"):
        for _ in range(iters):
            r = k.residual(t, V, D, P, M, n)
            J = _dense_jac(k, t, V, D, P, M, n)
            size = 1.0 + np.abs(V).max(axis=0, initial=0) + np.abs(D).max(axis=0, initial=0)
            # or down to the rounding of the equation's own terms (|dF/dz| |z|; a pipe's friction
            # term is 1e8 Pa at 1 m**3/s), below which no projection gets
            terms = np.einsum("ijn,jn->in", np.abs(J), np.abs(np.vstack([V, D])))
            conv = np.isfinite(r).all(axis=0) & (np.abs(r) < 1e-11 * size + 1e-13 * terms).all(axis=0)
            if conv.all():
                break
            for c in np.flatnonzero(~conv):
                if not (np.isfinite(r[:, c]).all() and np.isfinite(J[..., c]).all()):
                    continue
                dz = np.linalg.lstsq(J[..., c], -r[:, c], rcond=None)[0]
                V[:, c] += dz[:m]
                D[:, c] += dz[m:]
    return V, D, conv


def _energy_fns(comp: Any, overrides: Mapping[str, Any] | None, label: str):
    base = label.split("[")[0]
    zero = (lambda s: sympy.Integer(0))
    if overrides and base in overrides:
        e_fn, d_fn = overrides[base]
        e_m, d_m = ((lambda s: e_fn(comp, s)) if e_fn else zero), ((lambda s: d_fn(comp, s)) if d_fn else zero)
    else:
        e_m, d_m = getattr(comp, "energy", None), getattr(comp, "dissipation", None)
        if not callable(e_m) and not callable(d_m):
            return None, None
    for effect in comp.port_effects():  # (a heat port carries the dissipation away: the effect says what is left)
        if effect.dissipation is not None:
            d_m = (lambda s, effect=effect: effect.dissipation(comp, s))
    return (e_m if callable(e_m) else zero), (d_m if callable(d_m) else zero)


def _symbols_like_kernel(comp: Any, sizes):
    from .components import Symbols

    return Symbols(list(zip(comp.port_specs(), sizes)), [p.name for p in comp.active_parameters()],
                   [s.name for s in comp.active_states()], [v.name for v in comp.active_variables()],
                   [m.name for m in comp.modes], comp.active_effects)


def _check_energy(k: Any, comp: Any, sizes, data, e_fn: Callable | None, d_fn: Callable | None,
                  rtol: float) -> tuple[str, str]:
    from .ports import Power

    s = _symbols_like_kernel(comp, sizes)
    E = sympy.sympify(e_fn(s)) if e_fn else sympy.Integer(0)
    Dis = sympy.sympify(d_fn(s)) if d_fn else sympy.Integer(0)
    states = set(s.state_symbols)
    allowed_e = states | set(s.params) | set(s.modes) | {s.t}
    stray = E.free_symbols - allowed_e
    if stray:
        return "fail", (f"energy() must be a function of states, parameters and t only; it uses "
                        f"{sorted(map(str, stray))}")
    terms = [sympy.diff(E, x) * s.der(x) for x in s.state_symbols] + [sympy.diff(E, s.t)]
    dEdt = sum(terms, sympy.Integer(0))
    power = sympy.Integer(0)
    # the size of what is being balanced: each storage and port term on its own
    size = sum((sympy.Abs(x) for x in terms), sympy.Abs(Dis))
    for spec, size in zip(comp.port_specs(), sizes):
        if isinstance(spec, Power):
            ps = getattr(s, spec.name)
            es = ps.e if size > 1 else (ps.e,)
            fs = ps.f if size > 1 else (ps.f,)
            power += sum((a * b for a, b in zip(es, fs)), sympy.Integer(0))
            size += sum((sympy.Abs(a * b) for a, b in zip(es, fs)), sympy.Integer(0))
    args = [s.t, *s.local, *s.derivatives, *s.params, *s.modes]
    f = sympy.lambdify(args, [dEdt, Dis, power, size], modules="numpy")
    t, V, D, P, M = data
    V, D, conv = _project(k, data)
    if not conv.any():
        return "fail", "could not find any point where all residuals vanish (projection did not converge)"
    with np.errstate(all="ignore"):
        vals = [np.broadcast_to(np.asarray(x, dtype=float), (V.shape[1],))
                for x in f(t, *V, *D[:len(s.derivatives)], *P[:len(k.params)], *M)]
    de, di, pw, sz = (v[conv] for v in vals)
    gap = np.abs(de + di - pw)
    scale = sz + 1e-300
    worst = int(np.argmax(gap / scale))
    if gap[worst] / scale[worst] > rtol:
        return "fail", (f"dE/dt + dissipation = {de[worst] + di[worst]:.6g} W but the power in through the "
                        f"ports is {pw[worst]:.6g} W at a consistent point (relative gap "
                        f"{gap[worst] / scale[worst]:.2g} > {rtol:g}); dE/dt = {dEdt}, dissipation = {Dis}, "
                        f"power in = {power}")
    return "ok", f"balanced at {int(conv.sum())} consistent points (worst relative gap {gap[worst] / scale[worst]:.1e})"


#: a section starts a line: "Ports: ...", or "Ports" alone (numpy style, underlined or indented below)
_SECTION_RE = {sec: re.compile(rf"^\s*{sec}\s*(:.*)?$", re.M) for sec in DOC_SECTIONS}
#: a word model has no equations or states of its own
WORD_MODEL_SECTIONS = ("Ports", "Parameters")


def _check_doc(cls: type, sections: tuple[str, ...] = DOC_SECTIONS) -> list[str]:
    doc = cls.__doc__ or ""
    if not doc.strip():
        return [f"no docstring; it needs the sections {', '.join(sections)}"]
    missing = [sec for sec in sections if not _SECTION_RE[sec].search(doc)]
    return [f"docstring lacks the section(s) {', '.join(missing)} (a line starting '{missing[0]}:')"] \
        if missing else []


def _readable(comp: Any, s: Any, sizes) -> Callable[[Any], str]:
    """Expression -> text in the component's own names (``p.e``, ``q'``, ``port.f[1]``)."""
    from .ports import Power

    ren: dict[Any, Any] = {}
    for spec, size in zip(comp.port_specs(), sizes):
        if isinstance(spec, Power):
            ps = getattr(s, spec.name)
            es = ps.e if size > 1 else (ps.e,)
            fs = ps.f if size > 1 else (ps.f,)
            for i, (e, f) in enumerate(zip(es, fs)):
                idx = f"[{i}]" if size > 1 else ""
                ren[e] = sympy.Symbol(f"{spec.name}.e{idx}")
                ren[f] = sympy.Symbol(f"{spec.name}.f{idx}")
    for x, dx in zip(s.state_symbols, s.derivatives):
        ren[dx] = sympy.Symbol(f"{x.name}'")
    return lambda e: sympy.sstr(sympy.sympify(e).xreplace(ren))


def _check_dimensions(comp: Any, sizes, domain: str, e_fn: Callable | None, d_fn: Callable | None
                      ) -> tuple[str, str]:
    """Dimensional homogeneity of every equation, power ports, energy in J and dissipation in W."""
    from .dimensions import DimensionError, describe_dimension, dimension_of, equation_dimensions, port_power
    from .dimensions import symbol_dimensions
    from .ports import DOMAINS, Power

    problems: list[str] = []
    for spec in comp.port_specs():
        if isinstance(spec, Power):
            d = DOMAINS.get(spec.domain or domain)
            if d is not None:
                problems += [f"port {spec.name!r}: {msg}" for msg in port_power(d)]
    s = _symbols_like_kernel(comp, sizes)
    show = _readable(comp, s, sizes)
    try:
        dims = symbol_dimensions(comp, s, sizes, domain)
    except Exception as exc:  # noqa: BLE001 - a unit pint cannot read is the declarations check's finding
        return "skip", f"the declared units cannot all be read ({type(exc).__name__}: {exc})"
    modes = [m for m, decl in zip(s.modes, comp.modes) if not getattr(decl, "unit", "")]
    try:
        _, skipped = equation_dimensions([sympy.sympify(e) for e in comp.residuals(s)], dims, show, modes,
                                         set(s.params))
    except DimensionError as exc:
        problems.append(str(exc))
        skipped = []
    for fn, what, unit in ((e_fn, "energy()", "J"), (d_fn, "dissipation()", "W")):
        if fn is None:
            continue
        expr = sympy.sympify(fn(s))
        if expr == 0:
            continue
        try:
            got = dimension_of(expr, dims, show, set(s.params))
        except DimensionError as exc:
            problems.append(f"{what} = {show(expr)} is not dimensionally homogeneous: {exc}")
            continue
        from .dimensions import _Any, _dims

        if not isinstance(got, _Any) and got / _dims(unit):
            problems.append(f"{what} = {show(expr)} is {describe_dimension(got)}; expected "
                            f"{describe_dimension(_dims(unit))}")
    if problems:
        return "fail", "; ".join(problems)
    note = f" (not looked into: {', '.join(dict.fromkeys(skipped))})" if skipped else ""
    return "ok", f"every equation is dimensionally homogeneous{note}"


# ----- entry points -------------------------------------------------------------------------------
def check_components(components: Iterable[Any] | Mapping[str, Any], *, domain: str = "electrical",
                     points: int = 8, seed: int = 0, jac_rtol: float = 1e-5, energy_rtol: float = 1e-7,
                     energy: Mapping[str, Any] | None = None, docs: bool = True,
                     raise_on_failure: bool = True) -> ContractReport:
    """Check component classes or configured instances against the contract (see the module doc).

    ``components``: classes, instances or (name, class/instance) pairs, or a mapping name ->
    class/instance (the name labels the findings). ``domain``: the domain assumed for generic ports.
    ``points``: random points per check. ``energy``: per-name (energy_fn, dissipation_fn) overrides.
    ``docs=False`` skips the docstring check. Returns a :class:`ContractReport` of every finding; raises
    :class:`ContractError` listing every failure if any check failed and ``raise_on_failure``.
    """
    __tracebackhide__ = True  # (pytest: show the author's line, not the checker's)
    report = _check_components(components, domain=domain, points=points, seed=seed, jac_rtol=jac_rtol,
                               energy_rtol=energy_rtol, energy=energy, docs=docs)
    if raise_on_failure and not report.ok:
        raise ContractError(str(report))
    return report


def _check_components(components: Iterable[Any] | Mapping[str, Any], *, domain: str, points: int, seed: int,
                      jac_rtol: float, energy_rtol: float, energy: Mapping[str, Any] | None, docs: bool,
                      report: ContractReport | None = None) -> ContractReport:
    from .components import ModelError
    from .junctions import Junction
    from .models import Model

    if isinstance(components, Mapping):
        items = list(components.items())
    else:
        items = [(c[0], c[1]) if isinstance(c, tuple) and len(c) == 2 and isinstance(c[0], str) else
                 ((c.__name__ if isinstance(c, type) else type(c).__name__), c) for c in components]
    rng = np.random.default_rng(seed)
    report = report if report is not None else ContractReport()
    add = report.findings.append

    for label, item in items:
        cls = item if isinstance(item, type) else type(item)
        word_model = issubclass(cls, Model)
        if docs:
            doc_problems = _check_doc(cls, WORD_MODEL_SECTIONS if word_model else DOC_SECTIONS)
            add(Finding(label, "docstring", "fail" if doc_problems else "ok", "; ".join(doc_problems)))
        if word_model:
            # a word model is checked by building it with its defaults; its parts are components
            try:
                if isinstance(item, type):
                    item()
                add(Finding(label, "construct", "ok"))
            except Exception as exc:
                add(Finding(label, "construct", "fail", f"cannot be built with its defaults "
                                                        f"({type(exc).__name__}: {exc}); pass a configured instance"))
            continue
        for tag, comp in _instances(label, item, domain):
            if isinstance(comp, Exception):
                add(Finding(tag, "construct", "fail",
                            f"cannot be built with its defaults ({type(comp).__name__}: {comp}); pass a "
                            f"configured instance instead"))
                continue
            decl = _check_declarations(cls, comp, domain)
            add(Finding(tag, "declarations", "fail" if decl else "ok", "; ".join(decl)))
            if isinstance(comp, Junction):
                for chk in ("balance", "jacobian", "energy", "dimensions"):
                    add(Finding(tag, chk, "skip", "junction: its relations are generated by the compiler"))
                continue
            try:
                k, sizes = _kernel(comp)
            except (ModelError, Exception) as exc:
                add(Finding(tag, "balance", "fail", f"{type(exc).__name__}: {exc}"))
                try:  # (the dimensions need the equations only, not a kernel)
                    status, msg = _check_dimensions(comp, _sizes(comp), domain, *_energy_fns(comp, energy, tag))
                except Exception as exc2:  # noqa: BLE001
                    status, msg = "skip", f"the equations cannot be built: {type(exc2).__name__}: {exc2}"
                add(Finding(tag, "dimensions", status, msg))
                continue
            data = _random_inputs(k, comp, rng, points)
            # compare at consistent points where the projection converges: there the residual is ~0 and
            # finite differences do not lose digits to cancellation against a large residual
            Vp, Dp, conv = _project(k, data)
            data = (data[0], np.where(conv, Vp, data[1]), np.where(conv, Dp, data[2]), data[3], data[4])
            jac_problems, J = _check_jacobian(k, data, jac_rtol)
            rank = _check_rank(k, J)
            add(Finding(tag, "balance", "fail" if rank else "ok", "; ".join(rank)))
            add(Finding(tag, "jacobian", "fail" if jac_problems else "ok", "; ".join(jac_problems)))
            e_fn, d_fn = _energy_fns(comp, energy, tag)
            if e_fn is None and d_fn is None:
                add(Finding(tag, "energy", "skip", "not declared (no energy()/dissipation())"))
            else:
                try:
                    status, msg = _check_energy(k, comp, sizes, data, e_fn, d_fn, energy_rtol)
                except Exception as exc:
                    status, msg = "fail", f"energy()/dissipation() fail to evaluate: {type(exc).__name__}: {exc}"
                add(Finding(tag, "energy", status, msg))
            try:
                status, msg = _check_dimensions(comp, sizes, domain, e_fn, d_fn)
            except Exception as exc:  # noqa: BLE001 - reported, as every other check's failure
                status, msg = "fail", f"the dimensional analysis failed: {type(exc).__name__}: {exc}"
            add(Finding(tag, "dimensions", status, msg))
    return report


def check_plugin(name: str, *, samples: Mapping[str, Any] | None = None, raise_on_failure: bool = True,
                 **options: Any) -> ContractReport:
    """Load the plugin ``name`` (its distribution name, or its short name when one distribution claims it)
    and check every component it provides; ``samples`` gives configured instances for names whose defaults
    cannot build one. Other options as :func:`check_components`.

    The plugin's own problems are findings too (check ``"load"``: it failed to load, and its components
    cannot be checked; check ``"plugin"``: each problem :attr:`bondflow.plugins.PluginInfo.problems` lists,
    such as an undeclared API range or an entry point that names nothing), reported with every component's
    failures: raised together as one :class:`ContractError`, or returned with ``raise_on_failure=False``.
    A name that matches no plugin, or a short name several distributions claim, is refused with a
    :class:`ContractError` that lists them (there is no one plugin to check).
    """
    __tracebackhide__ = True
    from . import plugins

    try:
        info = plugins.resolve(name)
    except plugins.PluginError as exc:
        raise ContractError(f"check_plugin({name!r}): {exc}") from None
    report = ContractReport()
    label = f"plugin {info.label}"
    if info.status == "not loaded":
        plugins.load(info.distribution)
    if info.status != "loaded":
        why = info.error or plugins._manager().policy.why_unusable(info)
        report.findings.append(Finding(label, "load", "fail", f"it is {info.status}: {why}"))
    else:
        report.findings.append(Finding(label, "load", "ok", f"loaded {len(info.registered)} components"))
        for problem in info.problems:
            report.findings.append(Finding(label, "plugin", "fail", problem))
        comps = {n: (samples or {}).get(n, plugins.get_component(n)) for n in info.registered}
        defaults = dict(domain="electrical", points=8, seed=0, jac_rtol=1e-5, energy_rtol=1e-7, energy=None,
                        docs=True)
        unknown = set(options) - set(defaults)
        if unknown:
            raise TypeError(f"check_plugin() got unexpected options {sorted(unknown)}")
        _check_components(comps, report=report, **{**defaults, **options})
    if raise_on_failure and not report.ok:
        raise ContractError(str(report))
    return report


def entry_point_problems(pyproject: str | Any, modules: Iterable[Any] = (), ignore: Iterable[str] = ()) -> list[str]:
    """What is wrong with a plugin's entry points as its ``pyproject.toml`` declares them (read from the
    file, so a source tree is checked before it is installed): a ``bondflow`` entry point that is missing
    or not one, a component entry point that does not name a ``module:Class`` that loads a
    :class:`bondflow.Component` or :class:`bondflow.Model` subclass; and, given ``modules``, a public
    component class of theirs (in ``__all__``) that no entry point names, but for the names in ``ignore``
    (partial bases). Empty when all is well."""
    import tomllib
    from pathlib import Path

    from .components import Component
    from .models import Model
    from .plugins import COMPONENT_GROUP, GROUP, load_target

    meta = tomllib.loads(Path(pyproject).read_text())
    eps = meta.get("project", {}).get("entry-points", {})
    problems = []
    if len(eps.get(GROUP, {})) != 1:
        problems.append(f"expected one entry point in [project.entry-points.{GROUP}] (the plugin's short name = "
                        f"its plugin module), found {eps.get(GROUP, {})}")
    loaded = {}
    for name, target in eps.get(COMPONENT_GROUP, {}).items():
        if ":" not in target:
            problems.append(f"{name} = {target!r}: name the class it loads (module:Class)")
            continue
        try:
            cls = load_target(target)
        except Exception as exc:  # noqa: BLE001
            problems.append(f"{name} = {target!r} does not load: {type(exc).__name__}: {exc}")
            continue
        if not (isinstance(cls, type) and issubclass(cls, (Component, Model))):
            problems.append(f"{name} = {target!r} names {cls!r}, not a bondflow.Component or Model subclass")
            continue
        loaded[cls] = name
    for mod in modules:
        for attr in getattr(mod, "__all__", ()):
            obj = getattr(mod, attr)
            if isinstance(obj, type) and issubclass(obj, (Component, Model)) and obj not in loaded \
                    and obj.__module__ == mod.__name__ and attr not in set(ignore):
                problems.append(f"{mod.__name__}.{attr} is public (in __all__) but no entry point in "
                                f"{COMPONENT_GROUP!r} names it")
    return problems
