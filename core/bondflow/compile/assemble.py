"""Pass 4 of the compiler, assembly: the groups and the junction rows left as one :class:`CompiledDAE`.

:func:`assemble` joins the kernels pass's groups (their equations come first, group by group) and the
junction balances that the aliases pass kept (a sparse matrix of signed ones, the last rows), and gives
the model its names: every unknown's canonical name and unit, and every other name of it (each port's
effort and flow, each signal, by the dotted path of its leaf), made when first asked for by
:class:`Naming` (a large model's map of every alias takes a while to make, and a reduced model needs the
names of its kept unknowns only).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from ..units import fill_placeholders, simplify_unit
from .aliases import PortUnknowns
from .flatten import Flat
from .groups import Groups
from .system import CompiledDAE


def assemble(flat: Flat, ports: PortUnknowns, groups: Groups) -> CompiledDAE:
    """Pass 4, assembly: the :class:`CompiledDAE` of ``flat`` from its port unknowns and groups, not yet
    classified (its kinds, equation kinds and index are the structure pass's). n = max(equations,
    unknowns): the patterns stay square until the structure pass reports an imbalance."""
    kr, kv, kc = ports.kept
    n_var = groups.n_var
    A = sp.csr_matrix((kc.astype(float), (kr, kv)), shape=(len(ports.kept_ids), n_var))
    n_eq = groups.n_rows + len(ports.kept_ids)
    if n_eq > n_var:  # keep the patterns square until the analysis reports the imbalance
        A = sp.csr_matrix((A.data, A.indices, A.indptr), shape=(A.shape[0], n_eq))
    naming = Naming(flat, ports, groups)
    dae = CompiledDAE(leaves=flat.leaves, paths=flat.paths, groups=groups.groups, n=max(n_eq, n_var), names=None,
                      units=None, names_of=naming.names_of, alias=None, junction_matrix=A,
                      junction_leaves=ports.row_junction[ports.kept_ids], y0=groups.y0,
                      alias_builder=naming.alias_map, jrow0=groups.n_rows, resolver=naming.resolve)
    naming.dae = dae
    dae.n_eq, dae.n_var = n_eq, n_var
    for g, pd in zip(groups.groups, groups.port_units):
        g.port_domains = pd
    return dae


def port_label(flat: Flat, pid: int, k: int, letter: str) -> str:
    """The name of effort (``letter`` "e") or flow ("f") k of power port ``pid``: ``<leaf>.<port>.e`` for
    a scalar port, ``<leaf>.<port>.<the domain's pair name>`` for a vector one."""
    d = flat.domain_of(pid)
    base = flat.port_path(pid)
    if d.size == 1:
        return f"{base}.{letter}"
    return f"{base}.{(d.effort_names if letter == 'e' else d.flow_names)[k]}"


class Naming:
    """The names of a compiled model's unknowns: :meth:`names_of` (canonical names and units),
    :meth:`alias_map` (every name -> (unknown, sign)) and :meth:`resolve` (one name, without the map).
    ``dae`` is the model they name (set by :func:`assemble`; its own names are the fallback)."""

    def __init__(self, flat: Flat, ports: PortUnknowns, groups: Groups):
        self.flat, self.ports, self.n_var = flat, ports, groups.n_var
        self.dae: Any = None
        best_v, best_q, best_p, best_k = ports.best
        self.quality = np.full(groups.n_var, 9, dtype=np.int8)
        self.quality[best_v] = best_q
        #: the best-named port of each port unknown (unknown, power-port id, 2 k + 0 effort / 1 flow)
        self.best = (best_v, best_p, best_k.astype(np.int8))
        self.scalar = np.asarray(flat.pid_size, dtype=np.int64)[best_p] == 1
        self.unit_table = np.array([[d.effort_units[0], d.flow_units[0]] for d in flat.domains], dtype=object
                                   ).reshape(len(flat.domains), 2)
        self.signal_names = [(int(ports.raw_to_var[raw]), f"{flat.paths[i]}.{pname}", self._signal_unit(i, pname))
                             for (i, pname), raw in ports.sig_raw.items()]
        self.own_rows = [(own, own_units, [lv.name for lv in g.kernel.local[len(g.kernel.local) - own.shape[0]:]],
                          g.leaves) for g, own, own_units in zip(groups.groups, groups.own, groups.own_units)]
        self._leaf_at: dict[str, int] = {}
        self._name_at: dict[str, int] = {}

    def _signal_unit(self, i: int, pname: str) -> str:
        """A signal output's unit; ``{port.e}`` / ``{port.f}`` filled from the leaf's scalar power ports (an
        effort sensor's y is in the unit of the effort it measures)."""
        flat = self.flat
        unit = flat.leaves[i].port_spec(pname).unit
        if "{" not in unit:
            return unit
        power = [sp_ for sp_ in flat.specs[i] if sp_.kind == "power"]
        pu = {}
        for k, sp_ in enumerate(power):
            d = flat.domain_of(int(self.ports.leaf_pid0[i]) + k)
            if d.size == 1:
                pu[sp_.name] = (d.effort_units[0], d.flow_units[0])
        return simplify_unit(fill_placeholders(unit, pu))

    def names_of(self, idx: np.ndarray | None) -> tuple[list[str], list[str]]:
        """Names and units of the unknowns ``idx`` (every one when None), made when first asked for: a
        reduced model needs those of its kept unknowns only."""
        n_var = self.n_var
        want = np.ones(n_var, dtype=bool)
        if idx is not None:
            want[:] = False
            want[idx] = True
        names_a = np.full(n_var, None, dtype=object)
        units_a = np.full(n_var, "", dtype=object)
        self._port_names(want, names_a, units_a)
        q = self.quality.copy()
        for v, name, unit in self.signal_names:
            if want[v] and (names_a[v] is None or q[v] > 0):
                names_a[v], units_a[v], q[v] = name, unit, 0
        paths = self.flat.paths
        for own, own_units, own_names, members in self.own_rows:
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

    def _port_names(self, want: np.ndarray, names_a: np.ndarray, units_a: np.ndarray) -> None:
        """The port unknowns' names and units (of those ``want`` holds) into ``names_a``, ``units_a``."""
        flat = self.flat
        best_v, best_p, best_k = self.best
        paths, pid_name, pid_leaf_a = flat.paths, flat.pid_name, flat.pid_leaf
        chosen = want[best_v]
        scalar = self.scalar
        vs, ps, ks = best_v[chosen & scalar], best_p[chosen & scalar], best_k[chosen & scalar]
        names_a[vs] = [f"{paths[i]}.{pid_name[p]}.{'ef'[k]}" for i, p, k in
                       zip(pid_leaf_a[ps].tolist(), ps.tolist(), ks.tolist())]
        units_a[vs] = self.unit_table[flat.pid_domain_code[ps], ks]
        vector = chosen & ~scalar
        for v, p, kk in zip(best_v[vector].tolist(), best_p[vector].tolist(), best_k[vector].tolist()):
            k, letter = divmod(kk, 2)
            names_a[v] = port_label(flat, p, k, "ef"[letter])
            d = flat.domain_of(p)
            units_a[v] = (d.effort_units if letter == 0 else d.flow_units)[k]

    def alias_map(self) -> dict[str, tuple[int, int]]:
        """Every name of every unknown -> (index, sign): value = sign * y[index]."""
        flat, ports = self.flat, self.ports
        raw_to_var, raw_sign, pid_sign = ports.raw_to_var, ports.raw_sign, ports.pid_sign
        out: dict[str, tuple[int, int]] = {}
        pid_size = np.asarray(flat.pid_size, dtype=np.int64).tolist()
        e_start = ports.bond_base[flat.pid_bond].tolist()  # first effort raw variable of each power port
        for pid in range(len(flat.pid_leaf)):
            size = pid_size[pid]
            for k in range(size):
                e, f = e_start[pid] + k, e_start[pid] + size + k
                out[port_label(flat, pid, k, "e")] = (int(raw_to_var[e]), int(raw_sign[e]))
                out[port_label(flat, pid, k, "f")] = (int(raw_to_var[f]), int(raw_sign[f]) * int(pid_sign[pid]))
        for table in (ports.sig_raw, ports.sig_in):
            for (i, pname), raw in table.items():
                out[f"{flat.paths[i]}.{pname}"] = (int(raw_to_var[raw]), int(raw_sign[raw]))
        for v, nm in enumerate(self.dae.names):
            out.setdefault(nm, (v, 1))
        return out

    def resolve(self, name: str) -> tuple[int, int] | None:
        """``alias_map()[name]`` for one name, without building every name: a port variable
        ``<leaf>.<port>.<e, f or the domain's pair name>``, a signal ``<leaf>.<signal>``, or a
        variable's own name; None if it is none of these."""
        ports = self.ports
        head, _, last = name.rpartition(".")
        leaf_path, _, port = head.rpartition(".")
        i = self._leaf(leaf_path)
        if i is not None:
            found = self._port_variable(i, port, last)
            if found is not None:
                return found
        i = self._leaf(head)
        if i is not None:
            raw = ports.sig_raw.get((i, last), ports.sig_in.get((i, last)))
            if raw is not None:
                return int(ports.raw_to_var[raw]), int(ports.raw_sign[raw])
        if not self._name_at:
            names = self.dae.names
            self._name_at.update(zip(reversed(names), range(len(names) - 1, -1, -1)))  # the first of equal names
        v = self._name_at.get(name)
        return None if v is None else (v, 1)

    #: names resolved before the map of every leaf path is made (each a scan of the paths in C, a few ms
    #: at 400,000 leaves; the map held 30 MiB there, more than reading a few results is worth)
    SCANS = 16

    def _leaf(self, path: str) -> int | None:
        """The index of the leaf at ``path``, or None."""
        if self._leaf_at:
            return self._leaf_at.get(path)
        paths = self.flat.paths
        self._scans = getattr(self, "_scans", 0) + 1
        if self._scans > self.SCANS:
            self._leaf_at.update(zip(paths, range(len(paths))))
            return self._leaf_at.get(path)
        try:
            return paths.index(path)
        except ValueError:
            return None

    def _port_variable(self, i: int, port: str, last: str) -> tuple[int, int] | None:
        """(unknown, sign) of effort or flow ``last`` of leaf i's power port ``port``, or None."""
        flat, ports = self.flat, self.ports
        power = [sp_.name for sp_ in flat.specs[i] if sp_.kind == "power"]
        if port not in power:
            return None
        pid = int(ports.leaf_pid0[i]) + power.index(port)
        size, d = int(flat.pid_size[pid]), flat.domain_of(pid)
        if size == 1:
            k, is_f = {"e": (0, False), "f": (0, True)}.get(last, (-1, False))
        elif last in d.effort_names:
            k, is_f = d.effort_names.index(last), False
        else:
            k, is_f = (d.flow_names.index(last), True) if last in d.flow_names else (-1, False)
        if k < 0:
            return None
        raw = int(ports.bond_base[flat.pid_bond[pid]]) + k + (size if is_f else 0)
        return int(ports.raw_to_var[raw]), int(ports.raw_sign[raw]) * (int(ports.pid_sign[pid]) if is_f else 1)
