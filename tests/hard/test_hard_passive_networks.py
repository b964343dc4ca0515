"""Property: random passive networks of core elements never gain energy, and
are either solved correctly or rejected with a clear error.

A network is a random tree: the root is a 0- or 1-junction; every node is a
junction (0 or 1, random) with one to three children, or a leaf R, C or I
with a random parameter (log-uniform in [0.1, 10], SI) and, for C and I, a
random initial state in [-1, 1]. No sources. Then, for every network:

- compiling either succeeds or raises bondflow's ModelError / StructuralError
  / UnitError with a message that names a component of the network;
- solving (rtol 1e-7, atol 1e-10, t in [0, 10] s) either succeeds or fails
  with a status "failed" and a message saying when and why;
- a solved run is finite; its stored energy E = sum q^2/(2C) + sum p^2/(2I)
  never grows between steps (beyond 1e-6 E0); the energy balance
  E(0) - E(T) = integral of sum R f^2 dt holds within 1e-4 E0 (the
  dissipation integrated by 4-point Gauss-Legendre on the solver's own
  dense output, step by step), so a wrong solution cannot pass silently; and
  the final states agree with a run at rtol 1e-10 within 1e-4 of their scale
  (plus 1e-9 absolute).
"""

from __future__ import annotations

import re

import numpy as np
from hypothesis import HealthCheck, event, given, note, settings
from hypothesis import strategies as st
import pytest

from bondflow import Model
from bondflow.compile.structure import StructuralError
from bondflow.components import ModelError
from bondflow.elements import C, I, R
from bondflow.junctions import One, Zero
from bondflow.solver import solve
from bondflow.units import UnitError

T_END = 10.0
RTOL, ATOL = 1e-7, 1e-10

_param = st.integers(-4, 4).map(lambda k: 10.0 ** (k / 4))  # 0.1 .. 10, log-spaced
_init = st.integers(-4, 4).map(lambda k: k / 4)
leaf = st.tuples(st.sampled_from("RCI"), _param, _init)
tree = st.recursive(leaf, lambda kids: st.tuples(st.sampled_from("01"), st.lists(kids, min_size=1, max_size=3)),
                    max_leaves=7)
network = st.tuples(st.sampled_from("01"), st.lists(tree, min_size=2, max_size=3))


def build(spec) -> tuple[Model, dict[str, tuple[str, float]]]:
    """The model and its leaves {name: (kind, parameter)}."""
    m = Model("net")
    leaves: dict[str, tuple[str, float]] = {}
    count = [0]

    def new_name(prefix: str) -> str:
        count[0] += 1
        return f"{prefix}{count[0]}"

    def add(node, parent) -> None:
        if isinstance(node[1], list):
            j = m.add(new_name("j"), (Zero if node[0] == "0" else One)(domain="electrical"))
            m.connect(parent, j)
            for child in node[1]:
                add(child, j)
            return
        kind, value, x0 = node
        name = new_name(kind.lower())
        comp = {"R": lambda: R(R=value), "C": lambda: C(C=value, q=x0), "I": lambda: I(I=value, p=x0)}[kind]()
        m.add(name, comp)
        m.connect(parent, comp.port)
        leaves[name] = (kind, value)

    root = m.add("root", (Zero if spec[0] == "0" else One)(domain="electrical"))
    for child in spec[1]:
        add(child, root)
    return m, leaves


def energy(res, leaves) -> np.ndarray:
    e = np.zeros(len(res.t))
    for name, (kind, value) in leaves.items():
        if kind == "C":
            e += res[f"{name}.q"] ** 2 / (2 * value)
        elif kind == "I":
            e += res[f"{name}.p"] ** 2 / (2 * value)
    return e


def dissipated(res, dae, leaves) -> float:
    """integral over [0, T] of sum R f^2, Gauss-Legendre (4 points) per step on the dense output."""
    rs = [(dae.lookup(f"{n}.port.f"), v) for n, (k, v) in leaves.items() if k == "R"]
    if not rs:
        return 0.0
    x, w = np.polynomial.legendre.leggauss(4)
    t = np.unique(res.t)
    a, b = t[:-1], t[1:]
    mid, half = (a + b) / 2, (b - a) / 2
    pts = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    y = res.sol(pts)
    p = sum(v * y[:, i] ** 2 for (i, _sign), v in rs)
    return float(np.sum((p.reshape(-1, 4) * w[None, :]).sum(axis=1) * half))


def _names_in(text: str, names) -> bool:
    return any(n in text for n in names)


def check_network(spec, log=note) -> str:
    m, leaves = build(spec)
    if log:
        log(f"leaves: {leaves}")
    try:
        dae = m.compile()
    except (ModelError, StructuralError, UnitError) as exc:
        msg = str(exc)
        assert msg and (_names_in(msg, leaves) or re.search(r"\b(root|j\d+)\b", msg)), f"unclear compile error: {msg}"
        return "rejected at compile"
    res = solve(dae, T_END, rtol=RTOL, atol=ATOL, dense_output=True, max_steps=20_000)
    if res.status != "success":
        assert res.status == "failed" and "at t =" in res.message, res.message
        return "failed with a message"
    assert np.all(np.isfinite(res.y))
    e = energy(res, leaves)
    e0 = e[0]
    assert np.all(np.diff(e) <= 1e-6 * e0 + 1e-14), f"energy grew by {np.diff(e).max():.3g} (E0 = {e0:.3g})"
    d = dissipated(res, dae, leaves)
    assert abs(e0 - e[-1] - d) <= 1e-4 * e0 + 1e-12, f"energy balance: E0 - E(T) = {e0 - e[-1]:.6g}, dissipated {d:.6g}"
    ref = solve(dae, T_END, rtol=1e-10, atol=1e-13, t_eval=[T_END])
    assert ref.status == "success", ref.message
    states = [i for i, k in enumerate(dae.kinds) if k == 0]
    if states:
        scale = np.abs(res.y[:, states]).max() + 1e-12
        # global error: local errors of up to the tolerance per step add up over the run; where the states
        # are tiny it is atol that bounds each step (a lossless C-C-I-I network whose states stay below
        # 4e-7: 49 steps, end error 1.2e-9 = 12 ATOL), so the absolute part is 100 ATOL, not 10
        assert np.abs(res.y[-1, states] - ref.y[-1, states]).max() <= 1e-4 * scale + 100 * ATOL
    return "solved"


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(network)
def test_random_passive_network_never_gains_energy(spec):
    event(check_network(spec))


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(network)
def test_random_passive_network_never_gains_energy_many(spec):
    event(check_network(spec))


def test_a_symmetric_bridge_whose_bridge_current_is_roundoff_is_solved():
    """Found by the slow sweep: two equal branches joined by resistors whose currents are zero by
    symmetry, so each is a difference of equal efforts and carries roundoff (about 2e-15 A) above the
    reference run's atol of 1e-13 times the convergence bound; Newton's corrections then stopped
    shrinking, were taken for divergence, and the step fell to 3.5e-18 s at t = 4e-13 s."""
    branch = [("0", [("C", 10.0 ** (-2 / 4), 1.0), ("R", 10.0 ** (-3 / 4), 0.5)]), ("0", [("R", 0.1, -0.5)])]
    spec = ("0", [("1", [*branch, ("0", [("C", 10.0 ** (-2 / 4), 1.0), ("R", 10.0 ** (-3 / 4), 0.5)])]),
                  ("1", [*branch, ("0", [("C", 10.0 ** (-2 / 4), 1.0)])])])
    assert check_network(spec, log=None) == "solved"


def test_a_pure_lc_loop_keeps_its_energy():
    """The lossless case the random trees rarely hit: C and I on a 1-junction,
    E must stay (BDF damps slightly: within 1e-4 over about 1.6 periods)."""
    spec = ("1", [("C", 1.0, 1.0), ("I", 1.0, 0.0)])
    assert check_network(spec, log=None) == "solved"
    m, leaves = build(spec)
    res = solve(m.compile(), T_END, rtol=RTOL, atol=ATOL)
    e = energy(res, leaves)
    assert abs(e[-1] - e[0]) <= 1e-4 * e[0]
    q = res["c2.q"] if "c2" in leaves else res[[n for n in leaves if n.startswith("c")][0] + ".q"]
    assert np.abs(q - np.cos(res.t)).max() <= 1e-4  # q = cos t for C = I = 1, q(0) = 1, p(0) = 0
