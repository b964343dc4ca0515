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


def flatten(root: Model) -> Flat:
    leaves = [c for _, c in root.walk()]
    paths = [c.path for c in leaves]
    flat = Flat(leaves, paths)
    index = {id(c): i for i, c in enumerate(leaves)}
    pid, pid_leaf, pid_name, pid_spec = flat.pid, flat.pid_leaf, flat.pid_name, flat.pid_spec
    for i, comp in enumerate(leaves):
        specs = comp.port_specs()
        if not specs and isinstance(comp, Junction):
            raise ModelError(f"junction {paths[i]} has no bonds; connect it (model.connect(junction, port)) "
                             f"or remove it")
        for spec in specs:
            if spec.kind == "power":
                pid[(i, spec.name)] = len(pid_leaf)
                pid_leaf.append(i)
                pid_name.append(spec.name)
                pid_spec.append(spec)
    n_pid = len(pid_leaf)
    bond_of = [-1] * n_pid
    is_head = [False] * n_pid

    def leaf_of(ref: PortRef, model: Model) -> int:
        i = index.get(id(ref.owner))
        if i is None:
            raise ModelError(f"model {model.path or model.name or 'root'}: port {ref.path} belongs to "
                             f"{ref.owner!r}, which was never added to the model (use model.add)")
        return i

    for model in root.models():
        for a, b in model.connections:
            ra, rb = _resolve(a), _resolve(b)
            ia, ib = leaf_of(ra, model), leaf_of(rb, model)
            if ra.spec.kind == "power":
                if rb.spec.kind != "power":
                    raise ModelError(f"cannot bond power port {ra.path} to signal port {rb.path}")
                pa, pb = flat.pid[(ia, ra.name)], flat.pid[(ib, rb.name)]
                for p, ref in ((pa, ra), (pb, rb)):
                    if bond_of[p] >= 0:
                        raise ModelError(f"port {ref.path} is bonded twice; join more than two bonds with a "
                                         f"junction (Zero or One)")
                k = len(flat.bond_tail)
                flat.bond_tail.append(pa)
                flat.bond_head.append(pb)
                bond_of[pa] = bond_of[pb] = k
                is_head[pb] = True
            else:
                if rb.spec.kind != "signal":
                    raise ModelError(f"cannot link signal port {ra.path} to power port {rb.path}")
                if ra.spec.direction != "out" or rb.spec.direction != "in":
                    raise ModelError(f"a signal goes from an output to an input: {ra.path} is an "
                                     f"{ra.spec.direction}put, {rb.path} an {rb.spec.direction}put")
                key = (ib, rb.name)
                if key in flat.signal_src:
                    raise ModelError(f"signal input {rb.path} is linked twice")
                flat.signal_src[key] = (ia, ra.name)
    bond_of = np.asarray(bond_of, dtype=np.int64)
    is_head = np.asarray(is_head, dtype=bool)
    dangling = np.flatnonzero(bond_of < 0)
    if len(dangling):
        names = [flat.port_path(int(p)) for p in dangling[:6]]
        more = f" and {len(dangling) - 6} more" if len(dangling) > 6 else ""
        raise ModelError(f"dangling port{'s' if len(dangling) > 1 else ''}: {', '.join(names)}{more} "
                         f"{'is' if len(dangling) == 1 else 'are'} not connected; bond each to a component or a "
                         f"junction (a source, ground or sink closes a circuit)")
    for i, comp in enumerate(leaves):
        for spec in comp.port_specs():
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
    for i, comp in enumerate(flat.leaves):
        if isinstance(comp, Junction):
            ps = [flat.pid[(i, s.name)] for s in comp.port_specs()]
            a.extend(ps[1:])
            b.extend([ps[0]] * (len(ps) - 1))
    graph = sp.coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    label = label.tolist()
    declared: dict[int, tuple[str, int]] = {}
    for p, spec in enumerate(flat.pid_spec):
        if spec.domain is None:
            continue
        r = label[p]
        if r in declared and declared[r][0] != spec.domain:
            other = declared[r][1]
            raise ModelError(
                f"bond between different domains: {flat.port_path(other)} is {declared[r][0]}, "
                f"{flat.port_path(p)} is {spec.domain}; ports joined by bonds and junctions must share one "
                f"domain (use a TF or GY between domains)")
        declared.setdefault(r, (spec.domain, p))
    domains = []
    cache: dict[str, Domain] = {}
    for p in range(n):
        r = label[p]
        if r not in declared:
            members = [flat.port_path(q) for q in range(n) if label[q] == r][:6]
            raise ModelError(f"cannot tell the domain of ports {', '.join(members)}: they are joined only to "
                             f"generic elements; give one of them a domain (e.g. R(domain='electrical')) or "
                             f"bond it to a port of a known domain")
        name = declared[r][0]
        d = cache.get(name)
        if d is None:
            d = cache[name] = get_domain(name, f"{flat.port_path(p)}: ")
        domains.append(d)
    flat.pid_domain = domains
