"""Circuit checks that the compiler cannot make: a part of a circuit without a ground.

A circuit whose potentials are fixed only up to a constant compiles (every
equation holds structurally) but its iteration matrix is singular, and the
solver can only say so. :func:`check_grounded` finds such parts before a run
and names their pins.
"""

from __future__ import annotations

from typing import Any

from bondflow import Component, Model, ModelError
from bondflow.junctions import Junction

from .interfaces import ELECTRICAL
from .passive import Ground, IdealTransformer
from .semiconductors import IdealOpAmp


def _resolve(ref: Any) -> Any:
    while isinstance(ref.owner, Model):
        ref = ref.owner.exposed[ref.name]
    return ref


def _electrical_ports(comp: Component) -> list[str]:
    if isinstance(comp, Junction):
        return [p.name for p in comp.port_specs()]
    return [p.name for p in comp.port_specs() if getattr(p, "domain", None) == ELECTRICAL]


def _groups(comp: Component) -> tuple[list[list[str]], set[str]]:
    """Pins of one component that conduct to each other, and the pins it ties to the reference."""
    names = _electrical_ports(comp)
    if isinstance(comp, Ground):
        return [names], set(names)
    if isinstance(comp, IdealTransformer):  # galvanic isolation: two separate windings
        return [["p1", "n1"], ["p2", "n2"]], set()
    if isinstance(comp, IdealOpAmp):  # the output is driven against the (implicit) supply reference
        return [["in_p", "in_n"], ["out"]], {"out"}
    if type(comp).__module__.startswith("bondflow_electrical"):
        return [names], set()
    # a component of another library with electrical ports (e.g. a core SE on a pin) may fix a potential
    return [names], set(names)


def check_grounded(model: Model) -> None:
    """Raise :class:`bondflow.ModelError` if some connected part of the circuit has no ground.

    Pins are joined by bonds and nodes; inside a component, pins that conduct to each
    other (both windings of a transformer are separate parts). A part is grounded if it
    holds an :class:`~bondflow_electrical.passive.Ground`, an op-amp output or a pin of a
    component from another library (which may fix a potential).
    """
    parent: dict[tuple[int, str], tuple[int, str]] = {}
    label: dict[tuple[int, str], str] = {}
    grounded: set[tuple[int, str]] = set()
    pins: set[tuple[int, str]] = set()  # pins of components (junction ports only join them)

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    def union(a, b):
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb

    def key(comp: Component, port: str) -> tuple[int, str]:
        k = (id(comp), port)
        if k not in parent:
            parent[k] = k
            label[k] = f"{comp.path}.{port}" if comp.path else port
        return k

    for _, comp in model.walk():
        if isinstance(comp, Junction):
            ports = _electrical_ports(comp)
            for a, b in zip(ports, ports[1:]):
                union(key(comp, a), key(comp, b))
            for a in ports[:1]:
                key(comp, a)
            continue
        groups, tied = _groups(comp)
        for g in groups:
            for a, b in zip(g, g[1:]):
                union(key(comp, a), key(comp, b))
            pins.update(key(comp, a) for a in g)
        grounded.update(key(comp, p) for p in tied)
    for sub in model.models():
        for a, b in sub.connections:
            ra, rb = _resolve(a), _resolve(b)
            ka, kb = (ra.owner, ra.name), (rb.owner, rb.name)
            if (id(ka[0]), ka[1]) in parent and (id(kb[0]), kb[1]) in parent:
                union((id(ka[0]), ka[1]), (id(kb[0]), kb[1]))
    roots_grounded = {find(k) for k in grounded}
    parts: dict[tuple[int, str], list[str]] = {}
    for k in pins:
        parts.setdefault(find(k), []).append(label[k])
    floating = [sorted(p) for r, p in parts.items() if r not in roots_grounded]
    if floating:
        part = floating[0]
        shown = ", ".join(part[:6]) + (" ..." if len(part) > 6 else "")
        raise ModelError(f"model {model.path or model.name or type(model).__name__}: the circuit part with pins "
                         f"{shown} has no ground, so its potentials are undetermined (the solver would find "
                         f"the system singular); add an ElectricalGround and join its pin p to one of these pins"
                         + (f" ({len(floating) - 1} more such part(s))" if len(floating) > 1 else ""))


__all__ = ["check_grounded"]
