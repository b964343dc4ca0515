"""Helpers that join body points by joints inside a model, and remember the pairs for drift reports."""

from __future__ import annotations

from typing import Any
from collections.abc import Iterable

from bondflow import Model, ModelError

from .components import Ground
from .joints import Revolute


def _record(model: Model, name: str, kind: str, p: Any, q: Any) -> None:
    joints = getattr(model, "_bf_joints", None)
    if joints is None:
        joints = []
        object.__setattr__(model, "_bf_joints", joints)
    joints.append((name, kind, p, q))


def _free_name(model: Model, stem: str) -> str:
    k = 1
    while f"{stem}{k}" in model.children:
        k += 1
    return f"{stem}{k}"


def pin(model: Model, p: Any, q: Any, name: str | None = None, *, effects: Iterable[str] | None = None,
        also: Iterable[Any] = (), **params: Any) -> Revolute:
    """Join points p and q by a :class:`Revolute` (added to ``model`` as ``name``) and return it.

    ``also``: more ports joined at q's side (e.g. a :class:`Torque` that drives the body at q)."""
    name = name or _free_name(model, "pin")
    joint = model.add(name, Revolute(effects=effects, **params))
    model.node(p, joint.a, name=f"{name}_na")
    model.node(joint.b, q, *also, name=f"{name}_nb")
    _record(model, name, "revolute", p, q)
    return joint


def ground_pin(model: Model, p: Any, at: tuple[float, float], name: str | None = None, **kw: Any) -> Revolute:
    """Pin point p to a :class:`Ground` at ``at`` = (x, y) [m]; the ground is ``<name>_ground``."""
    name = name or _free_name(model, "pivot")
    try:
        x, y = at
    except (TypeError, ValueError):
        raise ModelError(f"ground_pin {name}: at must be (x, y) in metres, got {at!r}") from None
    g = model.add(f"{name}_ground", Ground(x=x, y=y))
    return pin(model, g.port, p, name, **kw)


def weld(model: Model, p: Any, q: Any, name: str | None = None):
    """Join points p and q rigidly (a planar node: common velocity and angular velocity)."""
    name = name or _free_name(model, "weld")
    junction = model.node(p, q, name=name)
    _record(model, name, "weld", p, q)
    return junction


def pins(model: Model) -> list[tuple[str, str, Any, Any]]:
    """Every joint made by :func:`pin`/:func:`weld` in ``model`` and below: (path, kind, p, q)."""
    out = []
    for m in model.models():
        for name, kind, p, q in getattr(m, "_bf_joints", None) or ():
            out.append((f"{m.path}.{name}" if m.path else name, kind, p, q))
    return out
