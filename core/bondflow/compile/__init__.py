"""The compiler: a model tree to one DAE F(t, y, y') = 0.

1. :mod:`.flatten` resolves word models to leaf components, bonds and signal
   links and infers the domain of every port.
2. Bond variables are joined by junction equalities and two-term balances in
   a signed union-find (:mod:`.aliases`): one unknown per class.
3. Each component type's residuals and partial derivatives are derived once
   (:mod:`.kernels`) and evaluated over all instances through index arrays.
4. :mod:`.structure` classifies variables and equations and finds singular or
   index > 2 systems, naming the components involved.
"""

from __future__ import annotations

import gc
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..components import Component, ModelError, out_of_range
from ..junctions import Junction
from ..models import Model
from ..units import fill_placeholders, simplify_unit
from .aliases import eliminate as eliminate_aliases
from .flatten import Flat, flatten
from .kernels import kernel_for
from .structure import StructuralError, analyse
from .system import CompiledDAE, Group

#: a value not given (distinct from any value a user can give)
_ABSENT = object()

__all__ = ["compile_model", "CompiledDAE", "StructuralError"]


def _port_label(flat: Flat, pid: int, k: int, letter: str) -> str:
    d = flat.domain_of(pid)
    base = flat.port_path(pid)
    if d.size == 1:
        return f"{base}.{letter}"
    return f"{base}.{(d.effort_names if letter == 'e' else d.flow_names)[k]}"


def compile_model(root: Model, *, eliminate: bool = False) -> CompiledDAE:
    """Compile ``root`` (a :class:`~bondflow.models.Model`) into a :class:`CompiledDAE`.

    ``eliminate=True``: also substitute out the algebraic variables that one
    linear equation defines explicitly (a resistor's effort, a capacitor's
    voltage, a junction balance's last flow); the result is a
    :class:`~bondflow.compile.eliminate.ReducedDAE` with fewer unknowns, whose
    ``lookup`` covers the kept variables and ``value(name, y)`` (or
    ``Results[name]``) every variable. See :mod:`.eliminate`.

    Raises :class:`ModelError` (dangling port, domain clash, bad parameter),
    :class:`~bondflow.units.UnitError`, or :class:`StructuralError` (singular,
    index above two) with the components named.
    """
    # The compile makes a few small containers per component (keys, tuples, lists) and frees almost none
    # until it ends: the cyclic garbage collector's passes over the growing heap find nothing to free and
    # took about a fifth of the compile time of a 10,000-stage RC ladder (benchmarks/compile_scaling.py),
    # so it is paused meanwhile (reference counting still frees what is dropped) and restored after.
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        return _compile(root, eliminate)
    finally:
        if was_enabled:
            gc.enable()


def _compile(root: Model, eliminate: bool) -> CompiledDAE:
    if isinstance(root, Component):
        wrapper = Model("root")
        wrapper.add(root.name or type(root).__name__.lower(), root)
        root = wrapper
    flat = flatten(root)
    leaves, paths = flat.leaves, flat.paths
    sizes_pid = np.asarray(flat.pid_size, dtype=np.int64)
    n_bond = len(flat.bond_tail)
    bond_size = sizes_pid[flat.bond_tail] if n_bond else np.zeros(0, np.int64)
    bond_base = np.concatenate([[0], np.cumsum(2 * bond_size)]).astype(np.int64)
    n_raw = int(bond_base[-1])
    # signal outputs get one raw variable each
    sig_raw: dict[tuple[int, str], int] = {}
    specs_of, is_j = flat.specs, flat.is_junction
    for i, outputs in flat.signal_outputs:
        for name in outputs:
            sig_raw[(i, name)] = n_raw
            n_raw += 1

    pid_bond = flat.pid_bond
    pid_sign = np.where(flat.pid_is_head, 1, -1)

    # a leaf's power ports have consecutive ids in the order of its specs: the first one of each leaf
    pid_leaf_a = flat.pid_leaf
    leaf_pid0 = np.full(len(leaves), -1, dtype=np.int64)
    if len(pid_leaf_a):
        starts = np.flatnonzero(np.r_[True, pid_leaf_a[1:] != pid_leaf_a[:-1]])
        leaf_pid0[pid_leaf_a[starts]] = starts

    # junction equalities (pairs) and balances (rows), vectorised over all junction ports
    is_j_a = np.asarray(is_j, dtype=bool)
    junctions: list[int] = np.flatnonzero(is_j_a).tolist()
    bare = np.flatnonzero(is_j_a & (leaf_pid0 < 0))
    if len(bare):
        raise ModelError(f"junction {paths[int(bare[0])]} has no bonds")
    junction_of_leaf = np.full(len(leaves), -1, dtype=np.int64)
    junction_of_leaf[junctions] = np.arange(len(junctions))
    jp_pid_a = np.flatnonzero(is_j_a[pid_leaf_a]) if len(pid_leaf_a) else np.zeros(0, dtype=np.int64)
    jp_junc_a = junction_of_leaf[pid_leaf_a[jp_pid_a]]
    e_start_a = bond_base[pid_bond]
    kind_of_type = {t: 0 if t.kind == "0" else 1 for t in set(flat.types) if issubclass(t, Junction)}
    j_kind = np.array([kind_of_type[flat.types[i]] for i in junctions], dtype=np.int64)
    j_first = np.zeros(len(junctions), dtype=np.int64)
    if len(jp_junc_a):
        _, first_idx = np.unique(jp_junc_a, return_index=True)
        j_first = jp_pid_a[first_idx]
    j_size = sizes_pid[j_first] if len(junctions) else np.zeros(0, dtype=np.int64)
    j_row0 = np.concatenate([[0], np.cumsum(j_size)]).astype(np.int64)
    pa, pb, r_row, r_raw, r_c = [], [], [], [], []
    size_p = sizes_pid[jp_pid_a] if len(jp_pid_a) else np.zeros(0, dtype=np.int64)
    common_off = j_kind[jp_junc_a] * size_p  # 0-junction: efforts common; 1: flows
    other_off = (1 - j_kind[jp_junc_a]) * size_p
    not_first = jp_pid_a != j_first[jp_junc_a]
    head_c = np.where(flat.pid_is_head[jp_pid_a], 1.0, -1.0)  # bond pointing into the junction counts +
    for k in range(int(size_p.max()) if len(size_p) else 0):
        has = size_p > k
        m_ = has & not_first
        pa.append(e_start_a[jp_pid_a[m_]] + common_off[m_] + k)
        first_p = j_first[jp_junc_a[m_]]
        pb.append(e_start_a[first_p] + common_off[m_] + k)
        r_row.append(j_row0[jp_junc_a[has]] + k)
        r_raw.append(e_start_a[jp_pid_a[has]] + other_off[has] + k)
        r_c.append(head_c[has])
    cat = lambda xs, dt: np.concatenate(xs).astype(dt) if xs else np.zeros(0, dtype=dt)  # noqa: E731
    raw_to_var, raw_sign, kept, kept_ids = eliminate_aliases(
        n_raw, (cat(pa, np.int64), cat(pb, np.int64)), (cat(r_row, np.int64), cat(r_raw, np.int64), cat(r_c, float)))
    row_junction = np.repeat(np.asarray(junctions, dtype=np.int64), j_size)
    n_port_vars = int(raw_to_var.max()) + 1 if n_raw else 0
    raw_sign = raw_sign.astype(np.int8)
    # canonical names: prefer a component port over a junction's, and a bond's head over its tail;
    # then orient each unknown so that its canonical name reads it with sign +1 (value = sign * y)
    n_pid = len(flat.pid_leaf)
    is_junction = is_j_a[pid_leaf_a].astype(np.int64) if n_pid \
        else np.zeros(0, dtype=np.int64)
    quality_pid = 2 * is_junction + np.where(flat.pid_is_head, 0, 1)
    cand_var, cand_q, cand_pid, cand_k, cand_s = [], [], [], [], []
    for k in range(int(sizes_pid.max()) if n_pid else 0):
        has = np.flatnonzero(sizes_pid > k)
        base = bond_base[pid_bond[has]] + k
        for off in (0, 1):  # effort, flow
            raw = base + off * sizes_pid[has]
            cand_var.append(raw_to_var[raw])
            cand_q.append(quality_pid[has])
            cand_s.append(raw_sign[raw].astype(np.int64) * (pid_sign[has] if off else 1))
            cand_pid.append(has)
            cand_k.append(np.full(len(has), 2 * k + off))
    # the best-named port of each port variable: variable, quality, power-port id, 2 k + (0 effort, 1 flow)
    best_v = best_q = best_p = best_k = np.zeros(0, dtype=np.int64)
    if cand_var:
        cv, cq, cpid, ck, cs = (np.concatenate(x) for x in (cand_var, cand_q, cand_pid, cand_k, cand_s))
        # each variable's candidate of least quality, the first of equals (no sort: a minimum per variable)
        m = len(cv)
        best = np.full(n_port_vars, m * 4, dtype=np.int64)  # quality < 4
        np.minimum.at(best, cv, cq * m + np.arange(m))
        first = best[best < m * 4] % m  # in increasing variable order
        flip = np.zeros(n_port_vars, dtype=bool)
        flip[cv[first][cs[first] < 0]] = True
        raw_sign = np.where(flip[raw_to_var], -raw_sign, raw_sign).astype(np.int8)
        kept = (kept[0], kept[1], np.where(flip[kept[1]], -kept[2], kept[2]))
        best_v, best_q, best_p, best_k = cv[first], cq[first], cpid[first], ck[first]
    # signal inputs alias their source output
    sig_in: dict[tuple[int, str], int] = {key: sig_raw[src] for key, src in flat.signal_src.items()}

    # ----- groups of one type ---------------------------------------------------------------
    # by class, effects, options and ports first (a loop over the leaves), then by the port sizes (arrays)
    by_decl: dict[Any, list[int]] = {}
    no_options = Component.options
    # instances of a class without structural options that share its effects and port tuple share a
    # list, found by identities (one dict lookup per instance)
    shared: dict[tuple[type, int, int], list[int]] = {}
    for i in np.flatnonzero(~is_j_a).tolist():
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
        m_a = np.asarray(members, dtype=np.int64)
        n_power = sum(1 for s_ in specs if s_.kind == "power")
        if n_power:
            size_rows = sizes_pid[leaf_pid0[m_a][:, None] + np.arange(n_power)]  # (members, power ports)
            if (size_rows == size_rows[0]).all():  # the common case, and far cheaper than unique rows
                rows_u, inv = size_rows[:1], np.zeros(len(members), dtype=np.int64)
            else:
                rows_u, inv = np.unique(size_rows, axis=0, return_inverse=True)
                inv = inv.reshape(-1)
        else:
            rows_u, inv = np.zeros((1, 0), dtype=np.int64), np.zeros(len(members), dtype=np.int64)
        for u, row_u in enumerate(rows_u.tolist()):
            it = iter(row_u)
            sizes = tuple([next(it) if s_.kind == "power" else 1 for s_ in specs])
            key = (cls, effects, sizes, options)
            if key in by_type:
                merged.add(key)
            by_type.setdefault(key, []).extend(m_a[inv == u].tolist() if len(rows_u) > 1 else members)
    # instances in model order, types in the order of their first instance (as before this grouping)
    for key in merged:
        by_type[key].sort()
    by_type = dict(sorted(by_type.items(), key=lambda kv: kv[1][0]))

    groups: list[Group] = []
    n_var = n_port_vars
    row = 0
    ev = 0
    y0_parts: list[tuple[np.ndarray, np.ndarray]] = []
    unit_cache: dict[Any, str] = {}
    state_units: list[tuple[np.ndarray, list[str]]] = []
    unit_map: dict[int, dict[str, tuple[str, str]]] = {}
    group_port_units: list[Any] = []
    for key, members in by_type.items():
        proto = leaves[members[0]]
        try:
            kernel = kernel_for(proto, key[2])
        except ModelError as exc:  # (a type's equations are made once: name the first instance, for its line)
            vector = [sp_.name for sp_, size in zip(proto.port_specs(), key[2]) if size > 1]
            why = (f"; its port{'s' if len(vector) > 1 else ''} {', '.join(repr(v) for v in vector)} "
                   f"{'are' if len(vector) > 1 else 'is'} bonded into a vector domain (planar: three efforts and "
                   f"flows), which the laws of {type(proto).__name__} may not take" if vector else "")
            raise ModelError(f"{paths[members[0]]}: {exc}{why}") from None
        N = len(members)
        m = len(kernel.local)
        L = np.empty((m, N), dtype=np.int64)
        S = np.ones((m, N), dtype=np.int8)
        specs = proto.port_specs()
        pos = 0
        power_k = 0
        port_pids: dict[str, np.ndarray] = {}
        for spec, size in zip(specs, key[2]):
            if spec.kind == "power":
                pids = leaf_pid0[np.asarray(members, dtype=np.int64)] + power_k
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
                src = sig_raw if spec.direction == "out" else sig_in
                raws = np.array([src[(i, spec.name)] for i in members], dtype=np.int64)
                L[pos] = raw_to_var[raws]
                S[pos] = raw_sign[raws]
                pos += 1
        n_own = m - pos  # states and internal variables
        own = n_var + np.arange(n_own * N, dtype=np.int64).reshape(n_own, N)
        L[pos:] = own
        n_var += n_own * N
        # parameters and initial values: defaults for all, then what each instance was given
        decls_p = {p.name: p for p in proto.active_parameters()}
        decls_s = [*proto.active_states(), *proto.active_variables()]
        P = np.empty((len(kernel.params), N))
        for r, pname in enumerate(kernel.params):
            default = decls_p[pname].default
            P[r] = np.nan if default is None else default
        y_own = np.array([getattr(d, "initial", getattr(d, "guess", 0.0)) for d in decls_s],
                         dtype=float).reshape(n_own, 1).repeat(N, axis=1)
        row_of = {d.name: r for r, d in enumerate(decls_s)}
        prow_of = {n_: r for r, n_ in enumerate(kernel.params)}
        power_specs = [sp_ for sp_ in specs if sp_.kind == "power"]

        port_domains = {sp_.name: flat.domains[flat.pid_domain_code[port_pids[sp_.name]]] for sp_ in power_specs}

        def port_units(j: int, port_domains=port_domains) -> dict[str, tuple[str, str]]:
            return {name: (ds[j].effort_units[0], ds[j].flow_units[0]) for name, ds in port_domains.items()}

        # given values: floats (SI) by name for all instances at once, then the rest instance by instance
        given = [leaves[i].values for i in members]
        convert: set[int] = set()
        for vname in set().union(*given):
            if vname in prow_of:
                target, r = P, prow_of[vname]
            elif vname in row_of:
                target, r = y_own, row_of[vname]
            else:
                continue  # a mode
            raws = [v.get(vname, _ABSENT) for v in given]
            is_float = np.array([isinstance(x, float) for x in raws], dtype=bool)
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
                    ukey = (decl.unit, tuple(flat.domain_of(port_pids[sp_.name][j]).name for sp_ in power_specs))
                    unit = unit_cache.get(ukey)
                    if unit is None:
                        unit = unit_cache[ukey] = fill_placeholders(decl.unit, port_units(j))
                    target[r, j] = comp.si_value(decl, unit)
        for r, pname in enumerate(kernel.params):  # (a value given as nan is not missing: _check_ranges has it)
            if decls_p[pname].default is not None:
                continue
            absent = [j for j, v in enumerate(given) if pname not in v]
            if not absent:
                continue
            j, decl = absent[0], decls_p[pname]
            raise ModelError(f"{paths[members[j]]}: parameter {decl.name!r} has no default and was not given "
                             f"(expected a value in {fill_placeholders(decl.unit, port_units(j)) or 'dimensionless'})")
        _check_ranges(kernel.params, decls_p, decls_s, P, y_own, members, leaves, paths, port_units)
        unit_map[members[0]] = port_units(0)
        group_port_units.append(port_domains)
        M = np.array([[leaves[i].mode_initial(md) for i in members] for md in proto.modes],
                     dtype=float).reshape(len(proto.modes), N)
        y0_parts.append((own.ravel(), y_own.ravel()))
        own_units: Any = [simplify_unit(fill_placeholders(d.unit, unit_map[members[0]])) if "{" in d.unit
                          else d.unit for d in decls_s]
        if N > 1 and power_specs and any("{" in d.unit for d in decls_s):
            # generic components of one type in several domains (an I as an inductor and as a rotor): each
            # instance's states take the units of its own ports' domains, not those of the group's first
            codes = np.stack([flat.pid_domain_code[port_pids[sp_.name]] for sp_ in power_specs])
            kinds_u, which = np.unique(codes, axis=1, return_inverse=True)
            if kinds_u.shape[1] > 1:
                first_of = [int(np.flatnonzero(which.reshape(-1) == k)[0]) for k in range(kinds_u.shape[1])]
                per_kind = [[simplify_unit(fill_placeholders(d.unit, port_units(j))) if "{" in d.unit else d.unit
                             for d in decls_s] for j in first_of]
                own_units = np.array(per_kind, dtype=object)[which.reshape(-1)].T  # (states, instances)
        state_units.append((own, own_units))
        st = list(kernel.state_local)
        g = Group(kernel, members, L, S, L[st], S[st], P, M, row, ev)
        groups.append(g)
        row += kernel.n_eq * N
        ev += kernel.n_events * N

    # junction rows left after alias elimination
    kr, kv, kc = kept
    A = sp.csr_matrix((kc.astype(float), (kr, kv)), shape=(len(kept_ids), n_var))
    jleaves = row_junction[kept_ids].tolist()
    n_eq = row + len(kept_ids)

    # names and units of the port and signal variables (chosen above)
    quality = np.full(n_var, 9, dtype=np.int64)
    quality[best_v] = best_q
    scalar = sizes_pid[best_p] == 1
    unit_table = np.array([[d.effort_units[0], d.flow_units[0]] for d in flat.domains], dtype=object
                          ).reshape(len(flat.domains), 2)
    def signal_unit(i: int, pname: str) -> str:
        """A signal output's unit; ``{port.e}`` / ``{port.f}`` filled from the leaf's scalar power ports (an
        effort sensor's y is in the unit of the effort it measures)."""
        unit = leaves[i].port_spec(pname).unit
        if "{" not in unit:
            return unit
        power = [sp_ for sp_ in specs_of[i] if sp_.kind == "power"]
        pu = {}
        for k, sp_ in enumerate(power):
            d = flat.domain_of(int(leaf_pid0[i]) + k)
            if d.size == 1:
                pu[sp_.name] = (d.effort_units[0], d.flow_units[0])
        return simplify_unit(fill_placeholders(unit, pu))

    signal_names = [(int(raw_to_var[raw]), f"{paths[i]}.{pname}", signal_unit(i, pname))
                    for (i, pname), raw in sig_raw.items()]
    own_rows = [(own, own_units, [lv.name for lv in g.kernel.local[len(g.kernel.local) - own.shape[0]:]], g.leaves)
                for g, (own, own_units) in zip(groups, state_units)]

    def names_of(idx: np.ndarray | None) -> tuple[list[str], list[str]]:
        """Names and units of the unknowns ``idx`` (every one when None), made when first asked for: a
        reduced model needs those of its kept unknowns only."""
        want = np.ones(n_var, dtype=bool)
        if idx is not None:
            want[:] = False
            want[idx] = True
        names_a = np.full(n_var, None, dtype=object)
        units_a = np.full(n_var, "", dtype=object)
        pid_name = flat.pid_name
        chosen = want[best_v]
        vs, ps, ks = best_v[chosen & scalar], best_p[chosen & scalar], best_k[chosen & scalar]
        names_a[vs] = [f"{paths[i]}.{pid_name[p]}.{'ef'[k]}" for i, p, k in
                       zip(pid_leaf_a[ps].tolist(), ps.tolist(), ks.tolist())]
        units_a[vs] = unit_table[flat.pid_domain_code[ps], ks]
        vector = chosen & ~scalar
        for v, p, kk in zip(best_v[vector].tolist(), best_p[vector].tolist(), best_k[vector].tolist()):
            k, letter = divmod(kk, 2)
            names_a[v] = _port_label(flat, p, k, "ef"[letter])
            d = flat.domain_of(p)
            units_a[v] = (d.effort_units if letter == 0 else d.flow_units)[k]
        q = quality.copy()
        for v, name, unit in signal_names:
            if want[v] and (names_a[v] is None or q[v] > 0):
                names_a[v], units_a[v], q[v] = name, unit, 0
        for own, own_units, own_names, members in own_rows:
            for r in range(own.shape[0]):
                at = np.flatnonzero(want[own[r]]).tolist()
                nm = own_names[r]
                names_a[own[r][at]] = [f"{paths[members[j]]}.{nm}" for j in at]
                units_a[own[r][at]] = own_units[r] if isinstance(own_units, list) else own_units[r][at]
        take = np.arange(n_var) if idx is None else np.asarray(idx, dtype=np.int64)
        names: list[str] = names_a[take].tolist()
        for j in np.flatnonzero(np.equal(names_a[take], None)).tolist():
            names[j] = f"_v{int(take[j])}"
        return names, units_a[take].tolist()

    y0 = np.zeros(n_var)
    for idx, vals in y0_parts:
        y0[idx] = vals

    def build_alias() -> dict[str, tuple[int, int]]:
        out: dict[str, tuple[int, int]] = {}
        pid_size = sizes_pid.tolist()
        e_start = bond_base[pid_bond].tolist()  # first effort raw variable of each power port
        for pid in range(len(flat.pid_leaf)):
            size = pid_size[pid]
            for k in range(size):
                e, f = e_start[pid] + k, e_start[pid] + size + k
                out[_port_label(flat, pid, k, "e")] = (int(raw_to_var[e]), int(raw_sign[e]))
                out[_port_label(flat, pid, k, "f")] = (int(raw_to_var[f]), int(raw_sign[f]) * int(pid_sign[pid]))
        for (i, pname), raw in sig_raw.items():
            out[f"{paths[i]}.{pname}"] = (int(raw_to_var[raw]), int(raw_sign[raw]))
        for (i, pname), raw in sig_in.items():
            out[f"{paths[i]}.{pname}"] = (int(raw_to_var[raw]), int(raw_sign[raw]))
        for v, nm in enumerate(dae.names):
            out.setdefault(nm, (v, 1))
        return out

    leaf_at: dict[str, int] = {}
    name_at: dict[str, int] = {}

    def resolve(name: str) -> tuple[int, int] | None:
        """``build_alias()[name]`` for one name, without building every name: a port variable
        ``<leaf>.<port>.<e, f or the domain's pair name>``, a signal ``<leaf>.<signal>``, or a
        variable's own name; None if it is none of these."""
        if not leaf_at:
            leaf_at.update(zip(paths, range(len(paths))))
        head, _, last = name.rpartition(".")
        leaf_path, _, port = head.rpartition(".")
        i = leaf_at.get(leaf_path)
        if i is not None:
            power = [sp_.name for sp_ in specs_of[i] if sp_.kind == "power"]
            if port in power:
                pid = int(leaf_pid0[i]) + power.index(port)
                size, d = int(sizes_pid[pid]), flat.domain_of(pid)
                if size == 1:
                    k, is_f = {"e": (0, False), "f": (0, True)}.get(last, (-1, False))
                elif last in d.effort_names:
                    k, is_f = d.effort_names.index(last), False
                else:
                    k, is_f = (d.flow_names.index(last), True) if last in d.flow_names else (-1, False)
                if k >= 0:
                    raw = int(bond_base[pid_bond[pid]]) + k + (size if is_f else 0)
                    return int(raw_to_var[raw]), int(raw_sign[raw]) * (int(pid_sign[pid]) if is_f else 1)
        i = leaf_at.get(head)
        if i is not None:
            raw = sig_raw.get((i, last), sig_in.get((i, last)))
            if raw is not None:
                return int(raw_to_var[raw]), int(raw_sign[raw])
        if not name_at:
            names = dae.names
            name_at.update(zip(reversed(names), range(len(names) - 1, -1, -1)))  # the first of equal names
        v = name_at.get(name)
        return None if v is None else (v, 1)

    if n_eq > n_var:  # keep the patterns square until the analysis reports the imbalance
        A = sp.csr_matrix((A.data, A.indices, A.indptr), shape=(A.shape[0], n_eq))
    dae = CompiledDAE(leaves=leaves, paths=paths, groups=groups, n=max(n_eq, n_var), names=None, units=None,
                      names_of=names_of,
                      alias=None, junction_matrix=A, junction_leaves=jleaves, y0=y0, alias_builder=build_alias,
                      jrow0=row, resolver=resolve)
    for g, pd in zip(groups, group_port_units):
        g.port_domains = pd
    (ry, cy), (rp, cp) = dae.coo_patterns()
    try:
        st = analyse(n_eq, n_var, (ry, cy), (rp, cp))
    except StructuralError as exc:
        raise _explain(exc, dae, n_eq, n_var) from None
    dae.kinds, dae.eq_kinds, dae.index = st.kinds, st.eq_kinds, st.index
    if eliminate:
        from .eliminate import eliminate_explicit

        return eliminate_explicit(dae)
    return dae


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


def _explain(exc: StructuralError, dae: CompiledDAE, n_eq: int, n_var: int) -> StructuralError:
    rows = [r for r in exc.rows if r < n_eq]
    cols = [c for c in exc.cols if c < n_var]
    owners = sorted({dae.equation_owner(r).split(" (")[0] for r in rows})
    eqs = [dae.equation_owner(r) for r in rows[:8]]
    var_names = [dae.names[c] for c in cols[:8]]
    if exc.kind == "singular":
        msg = (f"the model is structurally singular ({n_eq} equations, {n_var} unknowns): "
               f"over- or under-determined around {', '.join(owners) or 'nothing identifiable'}.\n"
               f"  equations involved: {'; '.join(eqs)}\n"
               f"  unknowns involved: {', '.join(var_names)}\n"
               f"  typical causes: two effort sources on one 0-junction, two flow sources on one 1-junction, "
               f"or a loop of junctions with no component to set its effort or flow")
    else:
        msg = (f"the model has index above two: the constraints from {', '.join(owners)} do not fix every "
               f"unknown after one differentiation.\n  constraints: {'; '.join(eqs)}\n"
               f"  unknowns left: {', '.join(var_names)}\n"
               f"  a position-level constraint between bodies or storages needs a velocity formulation")
    return StructuralError(msg, rows, cols, exc.kind)
