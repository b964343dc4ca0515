"""Seed example 2: the four-bar mechanism, rigid or flexible, from :class:`~bondflow_beam.Link` s.

Link data, geometry and torque law: :mod:`bondflow_joint.examples.fourbar` (ground pivots
O2 = (0, 0), O4 = (1, 0) m; T = T0 (1 - exp(-(t/tau)^2)), T0 = 0.01 N m, tau = 1 s; no gravity).
Flexible model: crank 1, connecting rod 6, follower 4 beam elements (Damić, Cohodar & Kulenović 2011). The only
difference between the two is the link effect ``flexible`` (the ``flexible`` argument below).
"""

from __future__ import annotations

from bondflow import Model
from bondflow_joint import Torque, ground_pin, pin
from bondflow_joint.examples.fourbar import CRANK, FOLLOWER, ROD, T0, TAU, TORQUE_LAW, LinkData, initial_points

from ..components import Link

ELEMENTS = {"crank": 1, "rod": 6, "follower": 4}


def _link(p, q, d: LinkData, n: int, flexible: bool, E_scale: float, beam_effects) -> Link:
    effects = ["flexible", *beam_effects] if flexible else []
    return Link(p=p, q=q, m=d.m, J=d.J, A=d.A, I=d.I, E=d.E * E_scale, n=n, effects=effects)


def fourbar(flexible: bool = False, T0: float = T0, tau: float = TAU, E_scale: float = 1.0,
            beam_effects: tuple[str, ...] = ("geometric_stiffening", "rotary_inertia"),
            elements: dict[str, int] | None = None) -> Model:
    """The four-bar: links ``crank``, ``rod``, ``follower``; pins O2, A, B, O4; torque ``drive``.

    ``E_scale`` multiplies every link's Young's modulus (the flexible result tends to the rigid one
    as it grows); ``elements`` overrides the mesh (default crank 1, rod 6, follower 4).
    """
    n = dict(ELEMENTS, **(elements or {}))
    P = initial_points()
    m = Model("fourbar")
    crank = m.add("crank", _link(P["O2"], P["A"], CRANK, n["crank"], flexible, E_scale, beam_effects))
    rod = m.add("rod", _link(P["A"], P["B"], ROD, n["rod"], flexible, E_scale, beam_effects))
    follower = m.add("follower", _link(P["O4"], P["B"], FOLLOWER, n["follower"], flexible, E_scale, beam_effects))
    drive = m.add("drive", Torque(expr=TORQUE_LAW, T0=T0, tau=tau))
    ground_pin(m, crank.a, P["O2"], "O2", also=(drive.port,))
    pin(m, crank.b, rod.a, "A")
    pin(m, rod.b, follower.b, "B")
    ground_pin(m, follower.a, P["O4"], "O4")
    return m


def crank_angle(res, flexible: bool) -> object:
    """The crank angle [rad] over time: the rigid crank's theta, or the flexible crank's first-node angle."""
    return res["crank.beam.e1.a1"] if flexible else res["crank.body.theta"]
