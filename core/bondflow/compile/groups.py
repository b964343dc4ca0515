"""Pass 3 of the compiler, kernels: the leaves grouped by component type, one kernel per type, index arrays.

A component *type* is its class, active effects, port sizes and structural options
(:func:`bondflow.compile.kernels.type_key`). :func:`group_kernels` groups the flattened model's leaves
by type, derives (or finds) each type's :class:`~bondflow.compile.kernels.Kernel`, and makes the
:class:`~bondflow.compile.system.Group` that evaluates every instance at once: the global index and
sign of each local unknown (port variables from the aliases pass, then each instance's own states and
internal variables, numbered after the port unknowns), the parameter values in SI (checked against
their declared bounds), the modes, and the initial values and units of the instances' own unknowns.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import repeat
from operator import attrgetter
from typing import Any

import numpy as np

from ..components import Component, ModelError, out_of_range
from ..units import fill_placeholders, simplify_unit
from .aliases import PortUnknowns
from .flatten import Flat
from .kernels import Kernel, kernel_for
from .system import Group

#: a value not given (distinct from any value a user can give)
_ABSENT = object()


@dataclass
class Groups:
    """What the kernels pass makes: ``groups`` (one :class:`Group` per component type, in the order of
    its first instance); ``n_var`` unknowns (the port unknowns, then each group's own ones, state or
    variable by instance); ``n_rows`` equation rows of the groups (the junction rows follow them);
    ``y0`` (n_var,) the initial values and guesses of the own unknowns (0 for the port unknowns); and
    per group ``own`` (its own unknowns, (n_own, N)), ``own_units`` (their units: a list by row, or an
    (n_own, N) object array where instances of one group sit in different domains) and
    ``port_units`` (power port -> the domain of each instance)."""

    groups: list[Group]
    n_var: int
    n_rows: int
    y0: np.ndarray
    own: list[np.ndarray]
    own_units: list[Any]
    port_units: list[dict[str, np.ndarray]]


def group_kernels(flat: Flat, ports: PortUnknowns) -> Groups:
    """Pass 3, kernels: the leaves of ``flat`` by type, each type's kernel and its instances' index
    arrays, parameters, modes and own unknowns (:class:`Groups`).

    Raises ModelError (a type whose equations cannot be made, a parameter without a default that was
    not given, a value out of its declared range or not finite) naming the first instance concerned,
    and UnitError for a value given in the wrong units."""
    groups: list[Group] = []
    own_all, units_all, domains_all, y0_parts = [], [], [], []
    n_var, row, ev = ports.n_port_vars, 0, 0
    unit_cache: dict[Any, str] = {}
    for key, members in _by_type(flat, ports.leaf_pid0).items():
        proto = flat.leaves[members[0]]
        kernel = _kernel(flat, proto, key[2], members)
        L, S, port_pids, pos = _index_arrays(flat, ports, kernel, proto, key[2], members)
        N = len(members)
        n_own = len(kernel.local) - pos  # states and internal variables
        own = n_var + np.arange(n_own * N, dtype=np.int64).reshape(n_own, N)
        L[pos:] = own
        n_var += n_own * N
        units = _PortUnits(flat, proto, port_pids)
        P, y_own = _values(flat, proto, kernel, members, units, unit_cache)
        M = np.array([[flat.leaves[i].mode_initial(md) for i in members] for md in proto.modes],
                     dtype=float).reshape(len(proto.modes), N)
        y0_parts.append((own.ravel(), y_own.ravel()))
        own_all.append(own)
        units_all.append(_own_units(flat, proto, members, units))
        domains_all.append(units.domains)
        st = list(kernel.state_local)
        groups.append(Group(kernel, members, L, S, L[st], S[st], P, M, row, ev))
        row += kernel.n_eq * N
        ev += kernel.n_events * N
    y0 = np.zeros(n_var)
    for idx, vals in y0_parts:
        y0[idx] = vals
    return Groups(groups, n_var, row, y0, own_all, units_all, domains_all)


def _by_type(flat: Flat, leaf_pid0: np.ndarray) -> dict[Any, list[int]]:
    """The non-junction leaves by type key (class, effects, port sizes, options): instances in model
    order, types in the order of their first instance. Grouped first by class, effects, options and
    port tuple (a loop over the leaves), then by the port sizes (arrays)."""
    leaves, specs_of = flat.leaves, flat.specs
    sizes_pid = np.asarray(flat.pid_size, dtype=np.int64)
    by_decl: dict[Any, list[int]] = {}
    no_options = Component.options
    # instances of a class without structural options that share its effects and port tuple share a
    # list, found by identities (one dict lookup per instance)
    shared: dict[tuple[type, int, int], list[int]] = {}
    for i in np.flatnonzero(~flat.junction_mask).tolist():
        comp = leaves[i]
        cls, specs_i, effects = type(comp), specs_of[i], comp.active_effects
        members = shared.get((cls, id(effects), id(specs_i)))
        if members is not None:
            members.append(i)
            continue
        ports_key = None if specs_i is cls.ports else tuple([(s_.kind, s_.name) for s_ in specs_i])
        plain = cls.options is no_options
        members = by_decl.setdefault((cls, effects, () if plain else comp.options(), ports_key), [])
        members.append(i)
        if plain:
            shared[(cls, id(effects), id(specs_i))] = members
    by_type: dict[Any, list[int]] = {}
    merged = set()  # types that gather more than one list (only those can be out of model order)
    for (cls, effects, options, _), members in by_decl.items():
        specs = specs_of[members[0]]
        rows_u, inv = _size_rows(specs, members, sizes_pid, leaf_pid0)
        for u, row_u in enumerate(rows_u.tolist()):
            it = iter(row_u)
            sizes = tuple([next(it) if s_.kind == "power" else 1 for s_ in specs])
            key = (cls, effects, sizes, options)
            if key in by_type:
                merged.add(key)
            by_type.setdefault(key, []).extend(np.asarray(members)[inv == u].tolist() if len(rows_u) > 1
                                               else members)
    for key in merged:
        by_type[key].sort()
    return dict(sorted(by_type.items(), key=lambda kv: kv[1][0]))


def _size_rows(specs: tuple, members: list[int], sizes_pid: np.ndarray, leaf_pid0: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of power-port sizes among ``members`` ((k, power ports)) and the row of each."""
    n_power = sum(1 for s_ in specs if s_.kind == "power")
    if not n_power:
        return np.zeros((1, 0), dtype=np.int64), np.zeros(len(members), dtype=np.int64)
    m_a = np.asarray(members, dtype=np.int64)
    size_rows = sizes_pid[leaf_pid0[m_a][:, None] + np.arange(n_power)]  # (members, power ports)
    if (size_rows == size_rows[0]).all():  # the common case, and far cheaper than unique rows
        return size_rows[:1], np.zeros(len(members), dtype=np.int64)
    rows_u, inv = np.unique(size_rows, axis=0, return_inverse=True)
    return rows_u, inv.reshape(-1)


def _kernel(flat: Flat, proto: Component, sizes: tuple[int, ...], members: list[int]) -> Kernel:
    """The type's kernel; its ModelError names the first instance (for its line in a scene) and, for a
    port bonded into a vector domain, says so."""
    try:
        return kernel_for(proto, sizes)
    except ModelError as exc:  # (a type's equations are made once: name the first instance, for its line)
        vector = [sp_.name for sp_, size in zip(proto.port_specs(), sizes) if size > 1]
        why = (f"; its port{'s' if len(vector) > 1 else ''} {', '.join(repr(v) for v in vector)} "
               f"{'are' if len(vector) > 1 else 'is'} bonded into a vector domain (planar: three efforts and "
               f"flows), which the laws of {type(proto).__name__} may not take" if vector else "")
        raise ModelError(f"{flat.paths[members[0]]}: {exc}{why}") from None


def _index_arrays(flat: Flat, ports: PortUnknowns, kernel: Kernel, proto: Component, sizes: tuple[int, ...],
                  members: list[int]) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray], int]:
    """(L, S, power-port ids, pos): the global index and sign of each port variable of the local unknowns,
    (m, N) (local value = S * y[L]; the rows from ``pos`` on, the own unknowns, are the caller's to fill),
    and the power-port id of each instance's power ports, by port name."""
    N, m = len(members), len(kernel.local)
    L = np.empty((m, N), dtype=np.int64)
    S = np.ones((m, N), dtype=np.int8)
    raw_to_var, raw_sign, bond_base, bond_size = ports.raw_to_var, ports.raw_sign, ports.bond_base, ports.bond_size
    pos = power_k = 0
    port_pids: dict[str, np.ndarray] = {}
    for spec, size in zip(proto.port_specs(), sizes):
        if spec.kind == "power":
            pids = ports.leaf_pid0[np.asarray(members, dtype=np.int64)] + power_k
            power_k += 1
            port_pids[spec.name] = pids
            b = flat.pid_bond[pids]
            sign_f = np.where(flat.pid_is_head[pids], 1, -1)
            for k in range(size):
                e_raw = bond_base[b] + k
                f_raw = e_raw + bond_size[b]
                L[pos + k] = raw_to_var[e_raw]
                S[pos + k] = raw_sign[e_raw]
                L[pos + size + k] = raw_to_var[f_raw]
                S[pos + size + k] = raw_sign[f_raw] * sign_f
            pos += 2 * size
        else:
            src = ports.sig_raw if spec.direction == "out" else ports.sig_in
            raws = np.array([src[(i, spec.name)] for i in members], dtype=np.int64)
            L[pos] = raw_to_var[raws]
            S[pos] = raw_sign[raws]
            pos += 1
    return L, S, port_pids, pos


class _PortUnits:
    """The domains of a group's power ports, by instance: ``domains`` (port -> (N,) object array of
    Domains), ``of(j)`` (port -> (effort unit, flow unit) of instance j), ``names(j)`` (the domains'
    names of instance j, a key for the units of its values)."""

    def __init__(self, flat: Flat, proto: Component, port_pids: dict[str, np.ndarray]):
        self.pids = port_pids
        self.power = [sp_ for sp_ in proto.port_specs() if sp_.kind == "power"]
        self.domains = {sp_.name: flat.domains[flat.pid_domain_code[port_pids[sp_.name]]] for sp_ in self.power}
        self.flat = flat

    def of(self, j: int) -> dict[str, tuple[str, str]]:
        return {name: (ds[j].effort_units[0], ds[j].flow_units[0]) for name, ds in self.domains.items()}

    def names(self, j: int) -> tuple[str, ...]:
        return tuple(self.flat.domain_of(self.pids[sp_.name][j]).name for sp_ in self.power)


_VALUES = attrgetter("values")


def _values(flat: Flat, proto: Component, kernel: Kernel, members: list[int], units: _PortUnits,
            unit_cache: dict[Any, str]) -> tuple[np.ndarray, np.ndarray]:
    """(P, y_own): the parameter values, (len(params), N), and the initial values and guesses of the own
    unknowns, (n_own, N), in SI: the declared defaults for all, then what each instance was given (floats
    by name for all instances at once, the rest converted instance by instance). Checked: every
    parameter without a default given, every value within its bounds and finite."""
    leaves = flat.leaves
    decls_p = {p.name: p for p in proto.active_parameters()}
    decls_s = [*proto.active_states(), *proto.active_variables()]
    N = len(members)
    P = np.empty((len(kernel.params), N))
    for r, pname in enumerate(kernel.params):
        default = decls_p[pname].default
        P[r] = np.nan if default is None else default
    y_own = np.array([getattr(d, "initial", getattr(d, "guess", 0.0)) for d in decls_s],
                     dtype=float).reshape(len(decls_s), 1).repeat(N, axis=1)
    row_of = {d.name: r for r, d in enumerate(decls_s)}
    prow_of = {n_: r for r, n_ in enumerate(kernel.params)}
    # (C-level maps over the instances: a large model has 100,000 of a type)
    given = list(map(_VALUES, map(leaves.__getitem__, members)))
    convert: set[int] = set()
    for vname in set().union(*given):
        if vname in prow_of:
            target, r = P, prow_of[vname]
        elif vname in row_of:
            target, r = y_own, row_of[vname]
        else:
            continue  # a mode
        raws = list(map(dict.get, given, repeat(vname), repeat(_ABSENT)))
        is_float = np.fromiter(map(isinstance, raws, repeat(float)), dtype=bool, count=len(raws))
        if is_float.all():
            target[r] = raws
            continue
        at = np.flatnonzero(is_float).tolist()
        target[r, at] = [raws[j] for j in at]
        convert.update(j for j in np.flatnonzero(~is_float).tolist() if raws[j] is not _ABSENT)
    for j in sorted(convert):
        comp = leaves[members[j]]
        for vname, raw in comp.values.items():
            if vname in prow_of:
                decl, target, r = decls_p[vname], P, prow_of[vname]
            elif vname in row_of:
                decl, target, r = decls_s[row_of[vname]], y_own, row_of[vname]
            else:
                continue  # a mode
            if not isinstance(raw, float):
                ukey = (decl.unit, units.names(j))
                unit = unit_cache.get(ukey)
                if unit is None:
                    unit = unit_cache[ukey] = fill_placeholders(decl.unit, units.of(j))
                target[r, j] = comp.si_value(decl, unit)
    _check_missing(flat, kernel, decls_p, given, members, units)
    _check_ranges(kernel.params, decls_p, decls_s, P, y_own, members, leaves, flat.paths, units.of)
    return P, y_own


def _check_missing(flat: Flat, kernel: Kernel, decls_p: dict[str, Any], given: list[dict[str, Any]],
                   members: list[int], units: _PortUnits) -> None:
    """A ModelError for the first instance that lacks a parameter without a default. (A value given as
    nan is not missing: :func:`_check_ranges` has it.)"""
    for pname in kernel.params:
        if decls_p[pname].default is not None:
            continue
        absent = [j for j, v in enumerate(given) if pname not in v]
        if not absent:
            continue
        j, decl = absent[0], decls_p[pname]
        raise ModelError(f"{flat.paths[members[j]]}: parameter {decl.name!r} has no default and was not given "
                         f"(expected a value in {fill_placeholders(decl.unit, units.of(j)) or 'dimensionless'})")


def _check_ranges(params: tuple[str, ...], decls_p: dict[str, Any], decls_s: list[Any], P: np.ndarray,
                  y_own: np.ndarray, members: list[int], leaves: list[Component], paths: list[str],
                  port_units: Any) -> None:
    """Every parameter value (P, (n_params, N), SI) finite and within its declared bounds, every initial
    value (y_own, (n_own, N)) finite; else a ModelError naming the instance, the value as given and the
    range. One vectorised test per parameter over all instances of a type."""
    for r, pname in enumerate(params):
        decl = decls_p[pname]
        ok = decl.bounds.mask(P[r]) if decl.bounds is not None else np.isfinite(P[r])
        if not ok.all():
            j = int(np.flatnonzero(~ok)[0])
            comp = leaves[members[j]]
            unit = simplify_unit(fill_placeholders(decl.unit, port_units(j)))
            raise ModelError(out_of_range(paths[members[j]], decl, float(P[r, j]), unit, comp.values.get(pname),
                                          default=pname not in comp.values))
    if y_own.size and not np.isfinite(y_own).all():
        r, j = map(int, np.argwhere(~np.isfinite(y_own))[0])
        decl = decls_s[r]
        comp = leaves[members[j]]
        raise ModelError(f"{paths[members[j]]}: initial value of {decl.name!r} = {comp.values.get(decl.name)!r} "
                         f"is not a finite number; expected a finite value in "
                         f"{simplify_unit(fill_placeholders(decl.unit, port_units(j))) or 'dimensionless'}")


def _own_units(flat: Flat, proto: Component, members: list[int], units: _PortUnits) -> Any:
    """The units of a group's own unknowns: a list by row (the first instance's ports' domains), or an
    (n_own, N) object array where generic components of one type sit in several domains (an I as an
    inductor and as a rotor: each instance's states take the units of its own ports' domains)."""
    decls_s = [*proto.active_states(), *proto.active_variables()]
    first = units.of(0)
    own_units: Any = [simplify_unit(fill_placeholders(d.unit, first)) if "{" in d.unit else d.unit
                      for d in decls_s]
    if len(members) > 1 and units.power and any("{" in d.unit for d in decls_s):
        codes = np.stack([flat.pid_domain_code[units.pids[sp_.name]] for sp_ in units.power])
        if (codes == codes[:, :1]).all():  # one domain for all (the common case, far cheaper than unique)
            return own_units
        kinds_u, which = np.unique(codes, axis=1, return_inverse=True)
        if kinds_u.shape[1] > 1:
            first_of = [int(np.flatnonzero(which.reshape(-1) == k)[0]) for k in range(kinds_u.shape[1])]
            per_kind = [[simplify_unit(fill_placeholders(d.unit, units.of(j))) if "{" in d.unit else d.unit
                         for d in decls_s] for j in first_of]
            own_units = np.array(per_kind, dtype=object)[which.reshape(-1)].T  # (states, instances)
    return own_units
