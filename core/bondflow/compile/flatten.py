"""Pass 1 of the compiler, flatten: the model tree to lists of leaf components, bonds and signal links.

Exposed ports of word models are resolved to the leaf ports behind them; every
power port must carry exactly one bond and every signal input exactly one
link. The domain of each generic port is inferred by joining the ports that
bonds and junctions tie together.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import chain, compress
from operator import getitem
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..components import _DECLARED_PORTS, Component, ModelError
from ..junctions import _PREFIXES, Junction
from ..models import Model
from ..ports import Domain, PortRef, Power, get_domain

_JUNCTION_PORTS = Junction.port_specs
#: at most this many signal links of a model are taken out of its ends' lists in place (more: the lists copied)
_FEW_LINKS = 16


@dataclass
class Flat:
    """The flattened model.

    ``leaves``: leaf components; ``pid_leaf`` / ``pid_name``: the leaf and
    port name of each power-port id; ``bond_tail`` / ``bond_head``: power-port
    ids of each bond; ``pid_bond``: the bond at each power port and whether the
    port is its head; ``signal_src``: (leaf, input) -> (leaf, output);
    ``domain_of(pid)``: the domain of a power port.
    """

    leaves: list[Component]
    paths: list[str]
    pid_leaf: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    pid_name: list[str] = field(default_factory=list)
    bond_tail: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    bond_head: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    pid_bond: np.ndarray | None = None
    pid_is_head: np.ndarray | None = None
    signal_src: dict[tuple[int, str], tuple[int, str]] = field(default_factory=dict)
    domains: np.ndarray | None = None  # (n_domains,) object array: the domains present
    pid_domain_code: np.ndarray | None = None  # (n_pid,) each power port's position in ``domains``
    #: (n_pid,) each power port's declared domain as a position in ``declared_names``, -1 for a generic
    #: port (kept until the domains are inferred)
    pid_declared: np.ndarray | None = None
    declared_names: list[str] = field(default_factory=list)
    specs: list[tuple] = field(default_factory=list)  # port specs of each leaf
    pid_size: np.ndarray | None = None  # (n_pid,) pairs of each power port (its domain's size)
    is_junction: list[bool] = field(default_factory=list)
    #: ``is_junction`` as a bool array (n_leaves,), which the passes index with arrays
    junction_mask: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    types: list[type] = field(default_factory=list)  # the class of each leaf
    signal_outputs: list[tuple[int, tuple[str, ...]]] = field(default_factory=list)  # (leaf, output names)

    @property
    def pid_spec(self) -> list[Power]:
        """The declaration of each power port (n_pid,), made when asked for."""
        return [sp_ for specs, j in zip(self.specs, self.is_junction) for sp_ in specs if j or sp_.kind == "power"]

    def domain_of(self, pid: int) -> Domain:
        return self.domains[self.pid_domain_code[pid]]

    def port_path(self, pid: int) -> str:
        return f"{self.paths[self.pid_leaf[pid]]}.{self.pid_name[pid]}"


def _resolve(ref: PortRef) -> PortRef:
    hops = 0
    while isinstance(ref.owner, Model):
        try:
            ref = ref.owner.exposed[ref.name]
        except KeyError:
            raise ModelError(f"model {ref.owner.path or ref.owner.name}: no exposed port {ref.name!r}") from None
        hops += 1
        if hops > 10_000:
            raise ModelError(f"exposed port {ref.path} refers to itself")
    return ref


def _leaves(model: Model, prefix: str, leaves: list[Component], paths: list[str], models: list[Model]) -> None:
    """Leaves below ``model`` depth first, with their dotted paths (as :func:`tree_path` gives them), and
    the word models (``model`` first)."""
    models.append(model)
    children = model.children
    if not any(issubclass(t, Model) for t in set(map(type, children.values()))):
        leaves.extend(children.values())
        paths.extend([prefix + name for name in children] if prefix else children)  # ("" + name is name)
        return
    for name, child in children.items():
        if isinstance(child, Model):
            _leaves(child, f"{prefix}{name}.", leaves, paths, models)
        else:
            leaves.append(child)
            paths.append(prefix + name)


def _port_specs(leaves: list[Component], types: list[type]) -> list[tuple]:
    """Each leaf's ``port_specs()``; for the classes that keep the declared ports or the junctions' own
    method, read without the call (once per leaf of a large model)."""
    declared = {t for t in set(types) if t.port_specs is _DECLARED_PORTS}
    junction = {t for t in set(types) if t.port_specs is _JUNCTION_PORTS}
    if not junction:
        return [c.ports if t in declared and not c._domains and not c._extra_ports else c.port_specs()
                for c, t in zip(leaves, types)]
    prefixes = _PREFIXES
    return [c.ports if t in declared and not c._domains and not c._extra_ports else
            (prefixes.get((c._domain, c._bonds)) or c.port_specs() if t in junction else c.port_specs())
            for c, t in zip(leaves, types)]


def flatten(root: Model) -> Flat:
    """Pass 1, flatten: the model tree under ``root`` to a :class:`Flat`: its leaf components depth first
    (word models resolved to the leaf ports behind their exposed ports), one power-port id per leaf power
    port, the bonds between them, the signal links, and the domain of every power port.

    Raises ModelError for a port bonded twice or left open, a signal input linked twice or not at all,
    an end that belongs to no component of the tree, or ports whose domain clashes or cannot be told."""
    leaves: list[Component] = []
    paths: list[str] = []
    models: list[Model] = []
    _leaves(root, f"{root.path}." if root.path else "", leaves, paths, models)
    flat = Flat(leaves, paths)
    flat.types = types = list(map(type, leaves))
    junction_types = {t for t in set(types) if issubclass(t, Junction)}
    flat.junction_mask = np.fromiter(map(junction_types.__contains__, types), dtype=bool, count=len(types))
    flat.is_junction = flat.junction_mask.tolist()
    flat.specs = _port_specs(leaves, types)
    positions, pid0, inputs = _power_ports(flat)
    tails, heads = _bonds(flat, models, positions, pid0)
    _join_ends(flat, tails, heads, inputs)
    _infer_domains(flat)
    return flat


def _power_ports(flat: Flat) -> tuple[_Positions, np.ndarray, list[tuple[int, tuple[str, ...]]]]:
    """Number the power ports: consecutive per leaf, in the order of its specs, so a port's id is its
    leaf's first id (``pid0``) plus its position among the leaf's power ports (:class:`_Positions`),
    from one table per spec tuple (shared by the instances of a class) or, for junctions (all of whose
    ports are power ports), one table of the bond positions b1, b2, ... Sets ``pid_leaf``, ``pid_name``,
    ``pid_declared`` with ``declared_names`` and ``signal_outputs``; returns the tables, the first ids and
    the leaves with signal inputs (with their input names).

    What a spec tuple gives (positions, port names, declared domains, signals) is worked out once per
    tuple; per leaf only references to it are kept (per port, lists of 800,000 specs and their domains
    held 13 MiB of a 100,000-cell compile)."""
    n_leaves = len(flat.leaves)
    # each leaf's spec tuple by identity (+ 1 for a junction's: ids are even), numbered; the tables are made
    # in the order of their first leaf (a junction without bonds is reported at the first)
    keys = np.fromiter(map(id, flat.specs), dtype=np.uint64, count=n_leaves)
    keys += flat.junction_mask
    _, first, code = np.unique(keys, return_index=True, return_inverse=True)
    junction_table: dict[str, int] = {}
    entries: list[Any] = [None] * len(first)
    for c in np.argsort(first).tolist():
        i = int(first[c])
        entries[c] = _spec_table(flat, i, flat.specs[i], flat.is_junction[i], junction_table)
    code = code.reshape(-1)
    codes = code.tolist()
    counts = np.array([len(e[1]) for e in entries], dtype=np.int64)[code] if n_leaves else np.zeros(0, np.int64)
    pid0 = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64) if n_leaves else np.zeros(0, np.int64)
    flat.pid_leaf = np.repeat(np.arange(n_leaves, dtype=np.int64), counts)
    flat.pid_name.extend(chain.from_iterable(map([e[1] for e in entries].__getitem__, codes)))
    flat.declared_names = sorted({d for e in entries for d in e[2] if d is not None})
    code_of: dict[Any, int] = {d: k for k, d in enumerate(flat.declared_names)}
    code_of[None] = -1
    declared = [tuple(map(code_of.__getitem__, e[2])) for e in entries]
    flat.pid_declared = np.fromiter(chain.from_iterable(map(declared.__getitem__, codes)), dtype=np.int64,
                                    count=len(flat.pid_leaf))
    # the few leaves with signal inputs or outputs, in leaf order
    inputs = [(i, entries[codes[i]][3]) for i in _leaves_with([bool(e[3]) for e in entries], code)]
    flat.signal_outputs.extend((i, entries[codes[i]][4]) for i in _leaves_with([bool(e[4]) for e in entries], code))
    return _Positions(code, [e[0] for e in entries]), pid0, inputs


def _leaves_with(flags: list[bool], code: np.ndarray) -> list[int]:
    """The leaves whose spec tuple's flag is set (``flags`` by code), ascending."""
    return np.flatnonzero(np.asarray(flags, dtype=bool)[code]).tolist() if any(flags) else []


def _spec_table(flat: Flat, i: int, specs: tuple, junction: bool, junction_table: dict[str, int]
                ) -> tuple[dict[str, int], tuple[str, ...], tuple[Any, ...], tuple[str, ...], tuple[str, ...]]:
    """(positions of the power ports by name, their names, their declared domains, signal inputs, signal
    outputs) of one spec tuple; a junction's positions are the shared table of b1, b2, ..."""
    if junction:
        if not specs:
            raise ModelError(f"junction {flat.paths[i]} has no bonds; connect it (model.connect(junction, port)) "
                             f"or remove it")
        while len(junction_table) < len(specs):
            junction_table[f"b{len(junction_table) + 1}"] = len(junction_table)
        return junction_table, tuple(sp_.name for sp_ in specs), tuple(sp_.domain for sp_ in specs), (), ()
    power = tuple([sp_ for sp_ in specs if sp_.kind == "power"])
    return ({sp_.name: k for k, sp_ in enumerate(power)}, tuple(sp_.name for sp_ in power),
            tuple(sp_.domain for sp_ in power),
            tuple([sp_.name for sp_ in specs if sp_.kind == "signal" and sp_.direction == "in"]),
            tuple([sp_.name for sp_ in specs if sp_.kind == "signal" and sp_.direction == "out"]))


class _Positions:
    """A power port's position among its leaf's power ports, from the leaf's spec tuple's table (port name
    -> position) found by the tuple's code: the codes are few, so looking the tables up by them makes no
    Python int per bond end (leaf indices would: 25 MiB of short-lived ints at 100,000 RC cells)."""

    def __init__(self, code: np.ndarray, tables: list[dict[str, int]]):
        self.code, self.tables = code, tables

    def __call__(self, leaves: np.ndarray, names: list[str]) -> np.ndarray:
        """The position of port ``names[k]`` of leaf ``leaves[k]``, each k."""
        tables = map(self.tables.__getitem__, self.code[leaves].tolist())
        return np.fromiter(map(getitem, tables, names), dtype=np.int64, count=len(names))


class _LeafIndex:
    """A leaf's index from its object's id: a sorted array searched (a dict of 40,000 ids costs more)."""

    def __init__(self, leaves: list[Component]):
        leaf_ids = np.fromiter(map(id, leaves), dtype=np.uint64, count=len(leaves))
        self.order = np.argsort(leaf_ids)
        self.sorted_ids = leaf_ids[self.order]

    def __call__(self, owners: list[Any]) -> tuple[np.ndarray, np.ndarray]:
        """The leaf index of each owner, and whether it is a leaf of this tree."""
        sorted_ids = self.sorted_ids
        ids = np.fromiter(map(id, owners), dtype=np.uint64, count=len(owners))
        at = np.minimum(np.searchsorted(sorted_ids, ids), max(len(sorted_ids) - 1, 0))
        found = sorted_ids[at] == ids if len(sorted_ids) else np.zeros(len(ids), dtype=bool)
        return self.order[at], found


def _bonds(flat: Flat, models: list[Model], positions: _Positions, pid0: np.ndarray
           ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The power-port ids of every bond's tail and head, model by model in connection order (an end at a
    word model's exposed port resolved to the leaf port behind it); the signal links go to
    ``flat.signal_src``."""
    leaf_index = _LeafIndex(flat.leaves)
    pid0_a = np.asarray(pid0, dtype=np.int64)
    tails: list[np.ndarray] = []
    heads: list[np.ndarray] = []
    for model in models:
        e = model._ends
        oa, na, sa, ob, nb, sb = (e[k::6] for k in range(6))
        if not oa:
            continue
        (ia, fa), (ib, fb) = leaf_index(oa), leaf_index(ob)
        if not (fa.all() and fb.all()):
            (ia, fa), (ib, fb) = _resolve_ends(model, leaf_index, (oa, na, sa, fa), (ob, nb, sb, fb))
        links = model._links  # connect() checked their kinds and directions
        if links:
            for k in links:
                key = (int(ib[k]), nb[k])
                if key in flat.signal_src:
                    raise ModelError(f"signal input {PortRef(ob[k], nb[k], sb[k]).path} is linked twice")
                flat.signal_src[key] = (int(ia[k]), na[k])
            keep = np.ones(len(ia), dtype=bool)
            keep[links] = False
            ia, ib = ia[keep], ib[keep]
            if len(links) <= _FEW_LINKS:  # (a few links among many bonds: dropped in place, not copied)
                for k in reversed(links):
                    del na[k], nb[k]
            else:
                na, nb = list(compress(na, keep.tolist())), list(compress(nb, keep.tolist()))
        # a port's id: its leaf's first id plus its position among the leaf's power ports (small ints, which
        # Python does not allocate: lists of 400,000 large ones held 30 MiB of a 100,000-cell compile)
        tails.append(pid0_a[ia] + positions(ia, na))
        heads.append(pid0_a[ib] + positions(ib, nb))
    return tails, heads


def _resolve_ends(model: Model, leaf_index: _LeafIndex, *ends: tuple[list, list, list, np.ndarray]
                  ) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Ends at a word model's exposed port replaced (in place) by the leaf port behind it; the leaf index
    of every end found again. An end that is still no leaf of the tree is a ModelError."""
    for owners, names, specs, found in ends:
        for k in np.flatnonzero(~found).tolist():
            if isinstance(owners[k], Model):
                r = _resolve(PortRef(owners[k], names[k]))
                owners[k], names[k], specs[k] = r.owner, r.name, r.spec
    again = [leaf_index(owners) for owners, _, _, _ in ends]
    for (owners, names, specs, _), (_, found) in zip(ends, again):
        if not found.all():
            k = int(np.flatnonzero(~found)[0])
            ref = PortRef(owners[k], names[k], specs[k])
            raise ModelError(f"model {model.path or model.name or 'root'}: port {ref.path} belongs to "
                             f"{ref.owner!r}, which was never added to the model (use model.add)")
    return again[0], again[1]


def _join_ends(flat: Flat, tails: list[np.ndarray], heads: list[np.ndarray], inputs: list[tuple[int, tuple[str, ...]]]
               ) -> None:
    """Set ``bond_tail``, ``bond_head``, ``pid_bond`` and ``pid_is_head``: every power port carries exactly
    one bond and every signal input one link, else a ModelError that names the port."""
    n_pid = len(flat.pid_leaf)
    flat.bond_tail = tail_a = np.concatenate(tails) if tails else np.zeros(0, dtype=np.int64)
    flat.bond_head = head_a = np.concatenate(heads) if heads else np.zeros(0, dtype=np.int64)
    ends = np.empty(2 * len(tail_a), dtype=np.int64)  # bond k's tail, then its head, in connection order
    ends[0::2], ends[1::2] = tail_a, head_a
    if len(ends) and np.bincount(ends, minlength=n_pid).max() > 1:
        _, first = np.unique(ends, return_index=True)
        again = np.setdiff1d(np.arange(len(ends)), first)[0]  # the first time a port is bonded again
        raise ModelError(f"port {flat.port_path(int(ends[again]))} is bonded twice; join more than two bonds "
                         f"with a junction (Zero or One)")
    bond_of = np.full(n_pid, -1, dtype=np.int64)
    bond_of[tail_a] = np.arange(len(tail_a))
    bond_of[head_a] = np.arange(len(head_a))
    is_head = np.zeros(n_pid, dtype=bool)
    is_head[head_a] = True
    dangling = np.flatnonzero(bond_of < 0)
    if len(dangling):
        names = [flat.port_path(int(p)) for p in dangling[:6]]
        more = f" and {len(dangling) - 6} more" if len(dangling) > 6 else ""
        raise ModelError(f"dangling port{'s' if len(dangling) > 1 else ''}: {', '.join(names)}{more} "
                         f"{'is' if len(dangling) == 1 else 'are'} not connected; bond each to a component or a "
                         "junction (a source, ground or sink closes a circuit; a point of a mechanism left free takes "
                         "a zero-effort source, FreeEnd in bondflow-joint)")
    for i, names_in in inputs:
        for name in names_in:
            if (i, name) not in flat.signal_src:
                raise ModelError(f"signal input {flat.paths[i]}.{name} is not connected; link a signal output "
                                 f"to it (model.connect(source.y, {flat.paths[i] or 'component'}.{name}))")
    flat.pid_bond, flat.pid_is_head = bond_of, is_head


def _infer_domains(flat: Flat) -> None:
    n = len(flat.pid_leaf)
    tails, heads = flat.bond_tail, flat.bond_head
    # a leaf's ports have consecutive power-port ids: join each port of a junction to its first one
    if n:
        pl = flat.pid_leaf
        same = np.r_[False, pl[1:] == pl[:-1]]
        first = np.maximum.accumulate(np.where(same, 0, np.arange(n)))
        join = same & flat.junction_mask[pl]
        tails = np.concatenate([tails, np.flatnonzero(join)])
        heads = np.concatenate([heads, first[join]])
    graph = sp.coo_matrix((np.ones(len(tails), dtype=np.int8), (tails, heads)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    # each port's declared domain as a code (-1: generic), then each joined set's first declared one
    names, codes = flat.declared_names, flat.pid_declared
    declared = np.flatnonzero(codes >= 0)
    set_code = np.full(int(label.max()) + 1 if n else 0, -1, dtype=np.int64)
    set_port = np.full(len(set_code), -1, dtype=np.int64)
    if len(declared):
        sets, first_k = np.unique(label[declared], return_index=True)
        set_port[sets] = declared[first_k]
        set_code[sets] = codes[declared[first_k]]
        clash = np.flatnonzero(codes[declared] != set_code[label[declared]])
        if len(clash):
            p = int(declared[clash[0]])
            other = int(set_port[label[p]])
            raise ModelError(
                f"bond between different domains: {flat.port_path(other)} is {names[codes[other]]}, "
                f"{flat.port_path(p)} is {names[codes[p]]}; ports joined by bonds and junctions must share one "
                f"domain (use a TF or GY between domains)")
    port_code = set_code[label] if n else np.zeros(0, dtype=np.int64)
    missing = np.flatnonzero(port_code < 0)
    if len(missing):
        members = [flat.port_path(int(q)) for q in np.flatnonzero(label == label[missing[0]])[:6]]
        raise ModelError(f"cannot tell the domain of ports {', '.join(members)}: they are joined only to "
                         f"generic elements; give one of them a domain (e.g. R(domain='electrical')) or "
                         f"bond it to a port of a known domain")
    first_of_name = {}
    for p in declared[np.unique(codes[declared], return_index=True)[1]].tolist() if len(declared) else []:
        first_of_name[names[codes[p]]] = p
    domains = [get_domain(name, f"{flat.port_path(first_of_name[name])}: ") for name in names]
    flat.domains = np.empty(len(domains), dtype=object)
    flat.domains[:] = domains
    flat.pid_domain_code = port_code
    flat.pid_declared = None  # (what the ports declare is in their domains now)
    flat.pid_size = np.array([d.size for d in domains], dtype=np.int64)[port_code] if n \
        else np.zeros(0, dtype=np.int64)
