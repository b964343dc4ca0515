"""Flattening: the model tree to lists of leaf components, bonds and signal links.

Exposed ports of word models are resolved to the leaf ports behind them; every
power port must carry exactly one bond and every signal input exactly one
link. The domain of each generic port is inferred by joining the ports that
bonds and junctions tie together.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..components import Component, ModelError
from ..junctions import Junction
from ..models import Model
from ..ports import Domain, PortRef, Power, get_domain


@dataclass
class Flat:
    """The flattened model.

    ``leaves``: leaf components; ``pid``: (leaf, port name) -> power-port id;
    ``pid_leaf`` / ``pid_name``: back; ``bond_tail`` / ``bond_head``: power-port
    ids of each bond; ``pid_bond``: the bond at each power port and whether the
    port is its head; ``signal_src``: (leaf, input) -> (leaf, output);
    ``pid_domain``: the domain of each power port.
    """

    leaves: list[Component]
    paths: list[str]
    pid: dict[tuple[int, str], int] = field(default_factory=dict)
    pid_leaf: list[int] = field(default_factory=list)
    pid_name: list[str] = field(default_factory=list)
    bond_tail: list[int] = field(default_factory=list)
    bond_head: list[int] = field(default_factory=list)
    pid_bond: np.ndarray | None = None
    pid_is_head: np.ndarray | None = None
    signal_src: dict[tuple[int, str], tuple[int, str]] = field(default_factory=dict)
    pid_domain: list[Domain] = field(default_factory=list)
    pid_spec: list[Power] = field(default_factory=list)
    specs: list[tuple] = field(default_factory=list)  # port specs of each leaf
    pid_size: list[int] = field(default_factory=list)  # pairs of each power port (its domain's size)
    is_junction: list[bool] = field(default_factory=list)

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


def _leaves(model: Model, prefix: str, leaves: list[Component], paths: list[str]) -> None:
    """Leaves below ``model`` depth first, with their dotted paths (as :func:`tree_path` gives them)."""
    for name, child in model.children.items():
        if isinstance(child, Model):
            _leaves(child, f"{prefix}{name}.", leaves, paths)
        else:
            leaves.append(child)
            paths.append(prefix + name)


def flatten(root: Model) -> Flat:
    leaves: list[Component] = []
    paths: list[str] = []
    _leaves(root, f"{root.path}." if root.path else "", leaves, paths)
    flat = Flat(leaves, paths)
    index = {id(c): i for i, c in enumerate(leaves)}
    pid, pid_leaf, pid_name, pid_spec = flat.pid, flat.pid_leaf, flat.pid_name, flat.pid_spec
    flat.is_junction = is_j = [isinstance(c, Junction) for c in leaves]
    flat.specs = specs_of = [c.port_specs() for c in leaves]
    for i in [i for i, specs in enumerate(specs_of) if not specs and is_j[i]][:1]:
        raise ModelError(f"junction {paths[i]} has no bonds; connect it (model.connect(junction, port)) "
                         f"or remove it")
    owned = [(i, spec) for i, specs in enumerate(specs_of) for spec in specs if spec.kind == "power"]
    pid_leaf.extend([i for i, _ in owned])
    pid_spec.extend([spec for _, spec in owned])
    pid_name.extend([spec.name for spec in pid_spec])
    pid.update(zip(zip(pid_leaf, pid_name), range(len(owned))))
    n_pid = len(pid_leaf)

    def leaf_of(ref: PortRef, model: Model) -> int:
        i = index.get(id(ref.owner))
        if i is None:
            raise ModelError(f"model {model.path or model.name or 'root'}: port {ref.path} belongs to "
                             f"{ref.owner!r}, which was never added to the model (use model.add)")
        return i

    tails, heads = flat.bond_tail, flat.bond_head
    add_tail, add_head, index_get = tails.append, heads.append, index.get
    for model in root.models():
        for oa, na, sa, ob, nb, sb in zip(*model._ends):
            if isinstance(oa, Model):
                ra = _resolve(PortRef(oa, na))
                oa, na, sa = ra.owner, ra.name, ra.spec
            if isinstance(ob, Model):
                rb = _resolve(PortRef(ob, nb))
                ob, nb, sb = rb.owner, rb.name, rb.spec
            ia, ib = index_get(id(oa)), index_get(id(ob))
            if ia is None or ib is None:
                leaf_of(PortRef(oa, na, sa), model), leaf_of(PortRef(ob, nb, sb), model)
            if sa.kind == "power":
                if sb.kind != "power":
                    raise ModelError(f"cannot bond power port {PortRef(oa, na).path} to signal port "
                                     f"{PortRef(ob, nb).path}")
                add_tail(pid[(ia, na)])
                add_head(pid[(ib, nb)])
            else:
                ra, rb = PortRef(oa, na, sa), PortRef(ob, nb, sb)
                if sb.kind != "signal":
                    raise ModelError(f"cannot link signal port {ra.path} to power port {rb.path}")
                if sa.direction != "out" or sb.direction != "in":
                    raise ModelError(f"a signal goes from an output to an input: {ra.path} is an "
                                     f"{sa.direction}put, {rb.path} an {sb.direction}put")
                key = (ib, rb.name)
                if key in flat.signal_src:
                    raise ModelError(f"signal input {rb.path} is linked twice")
                flat.signal_src[key] = (ia, ra.name)
    tail_a = np.asarray(tails, dtype=np.int64)
    head_a = np.asarray(heads, dtype=np.int64)
    ends = np.empty(2 * len(tails), dtype=np.int64)  # bond k's tail, then its head, in connection order
    ends[0::2], ends[1::2] = tail_a, head_a
    if len(ends) and np.bincount(ends, minlength=n_pid).max() > 1:
        _, first = np.unique(ends, return_index=True)
        again = np.setdiff1d(np.arange(len(ends)), first)[0]  # the first time a port is bonded again
        raise ModelError(f"port {flat.port_path(int(ends[again]))} is bonded twice; join more than two bonds "
                         f"with a junction (Zero or One)")
    bond_of = np.full(n_pid, -1, dtype=np.int64)
    bond_of[tail_a] = np.arange(len(tails))
    bond_of[head_a] = np.arange(len(heads))
    is_head = np.zeros(n_pid, dtype=bool)
    is_head[head_a] = True
    dangling = np.flatnonzero(bond_of < 0)
    if len(dangling):
        names = [flat.port_path(int(p)) for p in dangling[:6]]
        more = f" and {len(dangling) - 6} more" if len(dangling) > 6 else ""
        raise ModelError(f"dangling port{'s' if len(dangling) > 1 else ''}: {', '.join(names)}{more} "
                         f"{'is' if len(dangling) == 1 else 'are'} not connected; bond each to a component or a "
                         f"junction (a source, ground or sink closes a circuit)")
    for i, specs in enumerate(specs_of):
        for spec in specs:
            if spec.kind == "signal" and spec.direction == "in" and (i, spec.name) not in flat.signal_src:
                raise ModelError(f"signal input {paths[i]}.{spec.name} is not connected; link a signal output "
                                 f"to it (model.connect(source.y, {paths[i] or 'component'}.{spec.name}))")
    flat.pid_bond, flat.pid_is_head = bond_of, is_head
    _infer_domains(flat)
    return flat


def _infer_domains(flat: Flat) -> None:
    n = len(flat.pid_leaf)
    a = list(flat.bond_tail)
    b = list(flat.bond_head)
    # a leaf's ports have consecutive power-port ids: join each port of a junction to its first one
    if n:
        pl = np.asarray(flat.pid_leaf, dtype=np.int64)
        same = np.r_[False, pl[1:] == pl[:-1]]
        first = np.maximum.accumulate(np.where(same, 0, np.arange(n)))
        join = same & np.asarray(flat.is_junction, dtype=bool)[pl]
        a.extend(np.flatnonzero(join).tolist())
        b.extend(first[join].tolist())
    graph = sp.coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    label = label.tolist()
    declared: dict[int, tuple[str, int]] = {}
    spec_domain = [spec.domain for spec in flat.pid_spec]
    for p in [p for p, d in enumerate(spec_domain) if d is not None]:
        spec = flat.pid_spec[p]
        r = label[p]
        if r in declared and declared[r][0] != spec.domain:
            other = declared[r][1]
            raise ModelError(
                f"bond between different domains: {flat.port_path(other)} is {declared[r][0]}, "
                f"{flat.port_path(p)} is {spec.domain}; ports joined by bonds and junctions must share one "
                f"domain (use a TF or GY between domains)")
        declared.setdefault(r, (spec.domain, p))
    of_label: dict[int, Domain] = {}
    cache: dict[str, Domain] = {}
    for r, (name, p) in declared.items():
        d = cache.get(name)
        if d is None:
            d = cache[name] = get_domain(name, f"{flat.port_path(p)}: ")
        of_label[r] = d
    missing = [p for p, r in enumerate(label) if r not in of_label]
    if missing:
        r = label[missing[0]]
        members = [flat.port_path(q) for q in range(n) if label[q] == r][:6]
        raise ModelError(f"cannot tell the domain of ports {', '.join(members)}: they are joined only to "
                         f"generic elements; give one of them a domain (e.g. R(domain='electrical')) or "
                         f"bond it to a port of a known domain")
    flat.pid_domain = [of_label[r] for r in label]
    size_of = {r: d.size for r, d in of_label.items()}
    flat.pid_size = [size_of[r] for r in label]
