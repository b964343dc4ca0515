"""Compiled residuals, Jacobians and classification against hand derivations."""

import numpy as np
import pytest

from bondflow import Model, One, Zero
from bondflow.dae import ALGEBRAIC, CONSTRAINT, DIFFERENTIAL, INDEX2
from bondflow.elements import C, I, R, SE, SF, TF
from bondflow.testing import jacobian_error

from ..helpers import dc_motor, planar_push, series_rlc, set_value, values


def random_point(dae, rng):
    return rng.normal(size=dae.n), rng.normal(size=dae.n)


def kinds_by_name(dae):
    return {name: int(k) for name, k in zip(dae.names, dae.kinds)}


def test_series_rlc_residual_matches_hand_derivation(rng):
    E, Rv, L, Cv = 1.5, 2.0, 0.5, 0.1
    dae = series_rlc(E, Rv, L, Cv).compile()
    assert dae.n == 7 and dae.index == 1
    y, yp = random_point(dae, rng)
    v = lambda name: values(dae, y, name)  # noqa: E731
    dv = lambda name: values(dae, yp, name)  # noqa: E731
    i = v("r.port.f")
    assert v("l.port.f") == pytest.approx(i) and v("c.port.f") == pytest.approx(i)
    assert v("src.port.f") == pytest.approx(-i)  # the source's power-in flow
    expected = [
        v("src.port.e") - E,
        v("r.port.e") - Rv * i,
        dv("l.p") - v("l.port.e"),
        i - v("l.p") / L,
        dv("c.q") - i,
        v("c.port.e") - v("c.q") / Cv,
        v("src.port.e") - v("r.port.e") - v("l.port.e") - v("c.port.e"),
    ]
    got = dae.residual(0.0, y, yp)
    assert np.sort(np.abs(got)) == pytest.approx(np.sort(np.abs(expected)), rel=1e-12)
    assert jacobian_error(dae, 0.0, y, yp) < 1e-7


def test_series_rlc_classification():
    dae = series_rlc().compile()
    k = kinds_by_name(dae)
    assert k["l.p"] == DIFFERENTIAL and k["c.q"] == DIFFERENTIAL
    assert sum(1 for x in dae.kinds if x == ALGEBRAIC) == 5
    assert not (dae.kinds == INDEX2).any() and not (dae.eq_kinds == CONSTRAINT).any()
    assert dae.units[dae.names.index("r.port.e")] == "V"
    assert dae.units[dae.names.index("r.port.f")] == "A"


def test_dc_motor_gyrator(rng):
    V, Ra, La, K, J, b = 12.0, 1.0, 0.01, 0.05, 0.002, 1e-4
    dae = dc_motor(V, Ra, La, K, J, b).compile()
    assert dae.index == 1
    y, yp = random_point(dae, rng)
    # consistent state: choose currents and speed from the momenta and check the residual rows that hold them
    lam, h = 0.3, -0.7
    i, w = lam / La, h / J
    for name, val in [("La.p", lam), ("J.p", h), ("Ra.port.f", i), ("J.port.f", w), ("src.port.e", V),
                      ("Ra.port.e", Ra * i), ("b.port.e", b * w), ("gy.p1.e", K * w), ("gy.p2.e", K * i)]:
        set_value(dae, y, name, val)
    set_value(dae, y, "La.port.e", V - Ra * i - K * w)
    set_value(dae, y, "J.port.e", K * i - b * w)
    set_value(dae, yp, "La.p", V - Ra * i - K * w)
    set_value(dae, yp, "J.p", K * i - b * w)
    assert np.abs(dae.residual(0.0, y, yp)).max() < 1e-12
    # and a wrong back-emf shows up
    set_value(dae, y, "gy.p1.e", K * w + 0.1)
    assert np.abs(dae.residual(0.0, y, yp)).max() == pytest.approx(0.1)
    assert jacobian_error(dae, 0.0, *random_point(dae, rng)) < 1e-7
    k = kinds_by_name(dae)
    assert k["La.p"] == DIFFERENTIAL and k["J.p"] == DIFFERENTIAL and dae.units[dae.names.index("J.p")]


def gear_train(with_shaft: bool) -> Model:
    """SE torque -> 1(J1) -> TF(m) -> 1(J2, load R); optionally a torsion spring between TF and J2."""
    m = Model("gears")
    a, b = m.add("a", One(domain="rotational")), m.add("b", One(domain="rotational"))
    m.add("T", SE(E=2.0))
    m.add("J1", I(I=0.01))
    m.add("tf", TF(m=0.25))
    m.add("J2", I(I=0.2))
    m.add("load", R(R=0.05))
    m.connect(m.T.port, a)
    m.connect(a, m.J1.port)
    m.connect(a, m.tf.p1)
    if with_shaft:
        z = m.add("z", Zero())
        m.add("k", C(C=1e-3))
        m.connect(m.tf.p2, z)
        m.connect(z, m.k.port)
        m.connect(z, b)
    else:
        m.connect(m.tf.p2, b)
    m.connect(b, m.J2.port)
    m.connect(b, m.load.port)
    return m


def test_gear_train_rigid_is_index_two(rng):
    dae = gear_train(False).compile()
    assert dae.index == 2
    k = kinds_by_name(dae)
    assert k["J1.p"] == DIFFERENTIAL and k["J2.p"] == DIFFERENTIAL
    # the efforts on the two inertias are fixed only through the differentiated constraint w2 = m w1
    assert k["J1.port.e"] == INDEX2 and k["J2.port.e"] == INDEX2
    assert (dae.eq_kinds == CONSTRAINT).sum() >= 1
    y, yp = random_point(dae, rng)
    v = lambda name: values(dae, y, name)  # noqa: E731
    rows = [r for r in range(dae.n) if dae.equation_owner(r).startswith("tf ")]
    got = sorted(abs(dae.residual(0.0, y, yp)[rows]))
    # e1 = m e2 and f2 = -m f1 (power-in at both ports)
    want = sorted([abs(v("tf.p1.e") - 0.25 * v("tf.p2.e")), abs(v("tf.p2.f") + 0.25 * v("tf.p1.f"))])
    assert got == pytest.approx(want)
    assert jacobian_error(dae, 0.0, y, yp) < 1e-7


def test_gear_train_with_shaft_is_index_one(rng):
    dae = gear_train(True).compile()
    assert dae.index == 1
    assert jacobian_error(dae, 0.0, *random_point(dae, rng)) < 1e-7


def test_dependent_capacitors_on_a_zero_junction():
    m = Model("cc")
    z = m.add("z", Zero(domain="electrical"))
    m.add("src", SF(F=1.0))
    m.add("c1", C(C=1.0))
    m.add("c2", C(C=2.0))
    m.connect(m.src.port, z)
    m.connect(z, m.c1.port)
    m.connect(z, m.c2.port)
    dae = m.compile()
    k = kinds_by_name(dae)
    assert dae.index == 2
    assert k["c1.q"] == DIFFERENTIAL and k["c2.q"] == DIFFERENTIAL
    assert k["c1.port.f"] == INDEX2 and k["c2.port.f"] == INDEX2
    con = [dae.equation_owner(r) for r in np.flatnonzero(dae.eq_kinds == CONSTRAINT)]
    assert any(o.startswith("c1") for o in con) and any(o.startswith("c2") for o in con)


def test_dependent_inertias_on_a_one_junction():
    m = Model("ii")
    j = m.add("j", One(domain="translational"))
    m.add("f", SE(E=1.0))
    m.add("m1", I(I=1.0))
    m.add("m2", I(I=3.0))
    m.connect(m.f.port, j)
    m.connect(j, m.m1.port)
    m.connect(j, m.m2.port)
    dae = m.compile()
    k = kinds_by_name(dae)
    assert dae.index == 2
    assert k["m1.port.e"] == INDEX2 and k["m2.port.e"] == INDEX2
    assert dae.units[dae.names.index("m1.port.e")] == "N"


class Stage(Model):
    """One RC stage: inlet -> 1(R) -> 0(C) -> outlet."""

    def __init__(self, name=None, /, Rv=1.0, Cv=1.0):
        super().__init__(name)
        s, n = self.add("s", One()), self.add("n", Zero())
        self.add("r", R(R=Rv))
        self.add("c", C(C=Cv))
        self.expose("inlet", s)
        self.connect(s, self.r.port)
        self.connect(s, n)
        self.connect(n, self.c.port)
        self.expose("outlet", n)


class TwoStages(Model):
    def __init__(self, name=None, /):
        super().__init__(name)
        self.add("first", Stage(Rv=1.0, Cv=2.0))
        self.add("second", Stage(Rv=3.0, Cv=4.0))
        self.connect(self.first.outlet, self.second.inlet)
        self.expose("inlet", self.first.inlet)
        self.expose("outlet", self.second.outlet)


def test_nested_word_model_used_twice(rng):
    m = Model("top")
    m.add("src", SE(E=1.0, domain="electrical"))
    m.add("a", TwoStages())
    m.add("b", TwoStages())
    m.add("end", R(R=10.0))
    m.connect(m.src.port, m.a.inlet)
    m.connect(m.a.outlet, m.b.inlet)
    m.connect(m.b.outlet, m.end.port)
    dae = m.compile()
    names = set(dae.names)
    for path in ("a.first.c.q", "a.second.c.q", "b.first.c.q", "b.second.c.q"):
        assert path in names
    assert dae.param("b.second.r.R") == 3.0
    dae.set_param("b.second.r.R", "5 ohm")
    assert dae.param("b.second.r.R") == 5.0
    y, yp = random_point(dae, rng)
    # the changed parameter reaches the residual of that instance only
    i = values(dae, y, "b.second.r.port.f")
    row = [r for r in range(dae.n) if dae.equation_owner(r).startswith("b.second.r ")][0]
    assert dae.residual(0.0, y, yp)[row] == pytest.approx(values(dae, y, "b.second.r.port.e") - 5.0 * i)
    assert jacobian_error(dae, 0.0, y, yp) < 1e-7
    assert (dae.kinds == DIFFERENTIAL).sum() == 4


def test_vector_bonds_act_componentwise(rng):
    m = planar_push()
    dae = m.compile()
    assert "body.port.Fx" in dae.alias and "body.port.w" in dae.alias
    assert dae.units[dae.names.index(dae.names[dae.lookup("body.port.M")[0]])] == "N*m"
    assert dae.index == 1
    assert jacobian_error(dae, 0.0, *random_point(dae, rng)) < 1e-7


def test_kernels_pickle_and_rebuild(rng):
    import pickle

    dae = series_rlc().compile()
    y, yp = random_point(dae, rng)
    clone = pickle.loads(pickle.dumps(dae))
    # (the same code rebuilt from the same source in one process: identical)
    assert np.array_equal(clone.residual(0.3, y, yp), dae.residual(0.3, y, yp))
    assert (clone.jacobian(0.3, y, yp, 2.0) != dae.jacobian(0.3, y, yp, 2.0)).nnz == 0


def test_canonical_names_read_their_variable_with_sign_plus_one():
    """A source's port is a bond's tail: its power-in flow is minus the bond's flow. Its canonical
    name must still read the unknown as it is (value = +y), in the results and everywhere else."""
    from bondflow.solver import solve

    m = Model("sf")
    z = m.add("z", Zero(domain="electrical"))
    m.add("src", SF(F=1.0))
    m.add("r", R(R=2.0))
    m.connect(m.src.port, z)
    m.connect(z, m.r.port)
    dae = m.compile()
    for name in dae.names:
        assert dae.lookup(name)[1] == 1, name
    res = solve(dae, 1.0)
    assert res["src.port.f"][-1] == pytest.approx(-1.0)  # power-in: the source delivers 1 A
    assert res["r.port.f"][-1] == pytest.approx(1.0)
    assert res["r.port.e"][-1] == pytest.approx(2.0)


def test_two_flanges_joined_directly_meet_at_a_point():
    """Flange ports (pin=True) of a mechanical domain: connect(a, b) makes a node (common velocity,
    forces summing to zero), the Modelica meaning; plain bond-graph ports keep the bond's meaning
    (equal efforts, opposite power-in flows)."""
    from bondflow import Component, Power, State
    from bondflow.solver import solve

    def body(pin: bool):
        class Body(Component):
            ports = (Power("flange", "translational", pin=pin),)
            states = (State("v", "m/s"),)

            def equations(self, s):
                return [2.0 * s.der(s.v) - s.flange.e, s.flange.f - s.v]

        return Body

    for pin, sign in ((True, 1.0), (False, -1.0)):
        B = body(pin)
        m = Model("m")
        m.add("a", B(v=1.0))
        m.add("b", B(v=sign))
        m.connect(m.a.flange, m.b.flange)
        assert len(m.children) == (3 if pin else 2)  # a node junction was added for flanges
        res = solve(m.compile(), 1.0)
        assert res.status == "success", res.message
        assert np.allclose(res["a.v"], 1.0) and np.allclose(res["b.v"], sign)


def test_signals_through_word_models_exposed_ports_link_both_ways():
    """A constant inside one word model drives, through exposed signal ports on both sides (one of them
    nested), the effort source inside another; the RC it charges follows q = C E (1 - exp(-t / RC))."""
    from bondflow.elements import MSE
    from bondflow.signals import Constant
    from bondflow.solver import solve

    class Setpoint(Model):
        def __init__(self, name=None, /):
            super().__init__(name)
            self.add("k", Constant(k=2.0))
            self.expose("out", self.k.y)

    class Outer(Model):  # the exposed output is itself an exposed port of a word model inside
        def __init__(self, name=None, /):
            super().__init__(name)
            self.add("inner", Setpoint())
            self.expose("out", self.inner.out)

    class Drive(Model):
        def __init__(self, name=None, /):
            super().__init__(name)
            self.add("src", MSE(domain="electrical"))
            self.expose("u", self.src.u)
            self.expose("port", self.src.port)

    m = Model("rc")
    m.add("set", Outer())
    m.add("drive", Drive())
    m.connect(m.set.out, m.drive.u)
    s = m.add("s", One())
    m.connect(m.drive.port, s)
    m.connect(s, m.add("r", R(R=0.5)).port)
    m.connect(s, m.add("c", C(C=2.0)).port)
    res = solve(m.compile(), 3.0, rtol=1e-8, atol=1e-10, t_eval=[1.0, 3.0])
    assert res.success, res.message
    expected = 2.0 * 2.0 * (1.0 - np.exp(-np.array([1.0, 3.0]) / (0.5 * 2.0)))
    np.testing.assert_allclose(res["c.q"], expected, rtol=1e-6)
    assert res["drive.src.u"][-1] == pytest.approx(2.0)
