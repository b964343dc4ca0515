"""The contract kit: every built-in passes; each kind of broken component is caught."""

from __future__ import annotations

import pytest
import sympy

import bondflow
from bondflow import Param, Power, Signal, State
from bondflow import elements as el, signals as sg
from bondflow.builtins import COMPONENTS
from bondflow.testing import ContractError, check_components, check_plugin

#: stored energy and dissipation of the built-ins (the elements module cannot carry them itself)
BUILTIN_ENERGY = {
    "C": (lambda c, s: s.q ** 2 / (2 * s.C), None),
    "I": (lambda c, s: s.p ** 2 / (2 * s.I), None),
    "R": (None, lambda c, s: s.R * s.port.f ** 2),
    "MR": (None, lambda c, s: s.u * s.port.f ** 2),
    "TF": (None, None), "GY": (None, None), "MTF": (None, None), "MGY": (None, None),
    # e = q/C0 + k3 q^3 -> E = q^2/(2 C0) + k3 q^4 / 4
    "NonlinearC": (lambda c, s: s.q ** 2 / (2 * s.C0) + s.k3 * s.q ** 4 / 4, None),
    "NonlinearI": (lambda c, s: s.p ** 2 / (2 * s.L) + s.a * s.p ** 4 / 4, None),
    "NonlinearR": (None, lambda c, s: (s.R0 * s.port.f + s.b * s.port.f ** 3) * s.port.f),
    "EffortSensor": (None, None), "FlowSensor": (None, None),
}


def builtin_samples():
    comps = dict(COMPONENTS)
    comps["NonlinearC"] = el.NonlinearC(law="q/C0 + k3*q**3", C0=2.0, k3=0.5)
    comps["NonlinearI"] = el.NonlinearI(law="p/L + a*p**3", L=2.0, a=0.1)
    comps["NonlinearR"] = el.NonlinearR(law="R0*f + b*f**3", R0=2.0, b=0.1)
    comps["Expression"] = sg.Expression(expr="A*sin(w*t) + u1", inputs=1, A=2.0, w=3.0)
    return comps


def test_builtins_pass_the_contract(fresh_manager):
    report = check_components(builtin_samples(), energy=BUILTIN_ENERGY)
    assert report.ok
    for name in BUILTIN_ENERGY:
        assert report.status(name, "energy") == {"ok"}, name
    for name in ("C", "TF", "Sine", "MTF"):
        assert report.status(name, "jacobian") == {"ok"}


def test_check_plugin_core_by_name(fresh_manager):
    # classes that need construction arguments come as configured samples
    samples = {k: v for k, v in builtin_samples().items() if not isinstance(v, type)}
    report = check_plugin("core", samples=samples, energy=BUILTIN_ENERGY)
    assert set(report.components()) >= {"C", "Zero", "NonlinearC", "FlowSensor"}


DOC = """A test component.

    Ports: port.
    Parameters: C.
    States: q.
    Effects: none.
    Equations: q' = f, e = q/C.
    """


def _cap(energy_factor=0.5, extra_eq=None, eq_count=2, unit="{port.f}*s/{port.e}", doc=DOC, param=None):
    class Cap(bondflow.Component):
        __doc__ = doc
        ports = (Power("port", "electrical"),)
        parameters = (param or Param("C", unit, 1e-3, "capacitance"),)
        states = (State("q", "A*s", 0.0),)

        def equations(self, s):
            eqs = [s.der(s.q) - s.port.f, s.port.e - s.q / s.C]
            if extra_eq is not None:
                eqs[1] = extra_eq(s)
            return eqs[:eq_count]

        def energy(self, s):
            return energy_factor * s.q ** 2 / s.C

    return Cap


def test_good_component_passes_with_energy_declared():
    report = check_components([_cap()])
    assert report.status("Cap", "energy") == {"ok"} and report.status("Cap", "docstring") == {"ok"}


def test_wrong_energy_is_caught():
    with pytest.raises(ContractError, match=r"energy: dE/dt \+ dissipation"):
        check_components([_cap(energy_factor=1.0)])


def test_imbalanced_equations_are_caught():
    with pytest.raises(ContractError, match="1 equations for 2 unknowns"):
        check_components([_cap(eq_count=1)])


def test_dependent_equations_are_caught():
    with pytest.raises(ContractError, match="not independent"):
        check_components([_cap(extra_eq=lambda s: 2 * (s.der(s.q) - s.port.f))])


def test_bad_unit_and_undocumented_required_parameter_are_caught():
    with pytest.raises(ContractError, match="does not parse"):
        check_components([_cap(unit="blorp/s")])
    with pytest.raises(ContractError, match="no default and no doc"):
        check_components([_cap(param=Param("C", "F", None))])


def test_missing_docstring_sections_are_caught():
    with pytest.raises(ContractError, match="lacks the section.*Effects"):
        check_components([_cap(doc="Ports: a. Parameters: b. States: c. Equations: d.")])


def test_wrong_symbolic_jacobian_is_caught(monkeypatch):
    import bondflow.testing as kit

    real = kit._kernel

    def tampered(comp):
        k, sizes = real(comp)
        good = k.jacobian
        k.jacobian = lambda *a: 1.5 * good(*a)
        return k, sizes

    monkeypatch.setattr(kit, "_kernel", tampered)
    with pytest.raises(ContractError, match=r"symbolic .* finite difference"):
        check_components([_cap()])


def test_effects_are_checked_one_by_one():
    class Leaky(bondflow.Component):
        __doc__ = DOC
        ports = (Power("port", "hydraulic"),)
        parameters = (Param("C", "m**3/Pa", 1e-9, "compliance"),
                      Param("G", "m**3/s/Pa", None, "leak conductance", effect="leak"))
        states = (State("V", "m**3", 0.0),)
        effects = {"leak": "leak to ambient"}

        def equations(self, s):
            leak = s.G * s.port.e if "leak" in s.effects else 0
            return [s.der(s.V) - s.port.f + leak, s.port.e - s.V / s.C]

        def energy(self, s):
            return s.V ** 2 / (2 * s.C)

        def dissipation(self, s):
            return s.G * s.port.e ** 2 if "leak" in s.effects else sympy.Integer(0)

    report = check_components([Leaky])
    assert {f.component for f in report.findings} == {"Leaky", "Leaky[leak]"}
    assert report.status("Leaky", "energy") == {"ok"}

    class LeakyForgot(Leaky):
        def dissipation(self, s):
            return sympy.Integer(0)

    with pytest.raises(ContractError, match=r"LeakyForgot\[leak\]: energy"):
        check_components([LeakyForgot])


def test_signal_blocks_and_sensors():
    class Gain(bondflow.Component):
        __doc__ = DOC
        ports = (Signal("u", "in", "V"), Signal("y", "out", "A"))
        parameters = (Param("k", "A/V", 2.0, "gain"),)

        def equations(self, s):
            return [s.y - s.k * s.u]

    report = check_components([Gain])
    assert report.status("Gain", "jacobian") == {"ok"} and report.status("Gain", "energy") == {"skip"}


def test_name_class_pairs_are_accepted_and_label_the_findings():
    report = check_components([("MyCap", _cap())])
    assert report.components() == ["MyCap"] and report.ok


def test_trigonometric_constraint_rows_pass_the_jacobian_check():
    """Entries that are zero next to large ones (a rotated constraint) must not fail on round-off."""

    class Slider(bondflow.Component):
        __doc__ = DOC
        ports = (Power("a", "translational"), Power("b", "translational"), Signal("phi", "in", "rad"))
        parameters = (Param("s", "1", 3.0, "scale"),)

        def equations(self, s):
            return [s.a.f - s.b.f * sympy.cos(s.phi), s.a.e + s.b.e + s.s * (s.a.e * sympy.sin(s.phi) * 1e3)]

    report = check_components([Slider], points=32)
    assert report.status("Slider", "jacobian") == {"ok"}


def test_a_law_that_divides_by_zero_is_reported_not_a_key_error():
    """Issue 25: sympy folds f/0 to zoo, which its printer cannot write: the kit said KeyError: 'ComplexInfinity'."""

    class DivZero(bondflow.Component):
        __doc__ = DOC
        ports = (Power("port", "electrical"),)

        def equations(self, s):
            return [s.port.e - s.port.f / 0]

    report = check_components([DivZero], raise_on_failure=False)
    text = str(report)
    assert report.status("DivZero", "balance") == {"fail"}
    assert "DivZero: equation 1 (port_e0 + zoo*port_f0) is not finite for any value of its unknowns" in text
    assert "KeyError" not in text
    m = bondflow.Model("m")
    m.add("d", DivZero())
    m.add("s", el.SE(E=1.0, domain="electrical"))
    m.connect(m.s.port, m.d.port)
    with pytest.raises(bondflow.ModelError, match="is not finite for any value"):
        m.compile()


AUTHOR_TEST = '''
import bondflow
from bondflow import Param, Power, State
from bondflow.testing import check_components


class Leaky(bondflow.Component):
    """A capacitor whose capacitance is declared in ohm.

    Ports: port. Parameters: C. States: q. Effects: none. Equations: q' = f, e = q/C.
    """

    ports = (Power("port", "electrical"),)
    parameters = (Param("C", "ohm", 1e-3, "capacitance"),)
    states = (State("q", "A*s", 0.0),)

    def equations(self, s):
        return [s.der(s.q) - s.port.f, s.port.e - s.q / s.C]


def test_my_component():
    check_components([Leaky])  # the author's line
'''


def test_a_failing_check_shows_the_authors_line_not_the_kits(tmp_path):
    """Issue 26: pytest's traceback ran through the checker's frames; __tracebackhide__ hides them."""
    import subprocess
    import sys

    (tmp_path / "test_author.py").write_text(AUTHOR_TEST)
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--tb=long",
                        str(tmp_path / "test_author.py")], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 1
    out = r.stdout
    assert ">       check_components([Leaky])  # the author's line" in out
    assert "test_author.py:22: ContractError" in out
    assert "bondflow/testing.py" not in out  # no frame of the kit
    assert "Leaky: dimensions: equation 2 (port.e - q/C = 0) is not dimensionally homogeneous" in out


def _heat_mass(unit_S="J/K", unit_c="J/K", energy=None):
    class Mass(bondflow.Component):
        __doc__ = DOC
        ports = (Power("port", "thermal"),)
        parameters = (Param("c", unit_c, 1000.0, "heat capacity", bounds=">0"), Param("T0", "K", 300.0, "T at S = 0"))
        states = (State("S", unit_S, 0.0, "entropy"),)

        def equations(self, s):
            return [s.der(s.S) - s.port.f, s.port.e - s.T0 * sympy.exp(s.S / s.c)]

        def energy(self, s):
            return energy(s) if energy else s.c * s.T0 * sympy.exp(s.S / s.c)

    return Mass


def test_dimensions_catch_a_state_declared_in_the_wrong_unit():
    """Issue 26: a state temperature (here an entropy) declared in "m" passed every check."""
    report = check_components([_heat_mass(unit_S="m")], domain="thermal", raise_on_failure=False)
    (dims,) = [f for f in report.failures if f.check == "dimensions"]
    assert dims.component == "Mass"
    assert "equation 1 (S' - port.f = 0) is not dimensionally homogeneous" in dims.message
    assert "expected [length] / [time] (m/s), as S' has, but -port.f is [length] ** 2 * [mass] / [temperature] " \
           "/ [time] ** 3 (W/K)" in dims.message
    assert "the argument of exp" in dims.message or "energy()" in dims.message
    assert report.status(("Mass"), "energy") == {"ok"}  # (the energy check alone cannot see it)


def test_dimensions_of_energy_and_dissipation():
    report = check_components([_heat_mass(energy=lambda s: s.T0 * sympy.exp(s.S / s.c))], domain="thermal",
                              raise_on_failure=False)
    msgs = [f.message for f in report.failures if f.check == "dimensions"]
    assert msgs == ["energy() = T0*exp(S/c) is [temperature] (K); expected [length] ** 2 * [mass] / [time] ** 2 (J)"]


def test_dimensions_see_through_parameter_exponents_and_mode_switches():
    class Gas(bondflow.Component):
        __doc__ = DOC
        ports = (Power("port", "hydraulic"),)
        parameters = (Param("p0", "Pa", 1e5, "precharge"), Param("V0", "m**3", 1e-3, "gas volume"),
                      Param("n", "", 1.4, "polytropic exponent"), Param("G", "m**3/(s*Pa)", 1e-9, "leak"))
        states = (State("V", "m**3", 0.0, "oil volume"),)
        modes = (bondflow.Mode("open", 0.0, "1 open"),)

        def equations(self, s):
            law = s.port.e - s.p0 * s.V0 ** s.n * (s.V0 - s.V) ** -s.n  # Pa = Pa m**(3n) m**(-3n)
            return [s.der(s.V) - s.port.f, s.open * law + (1 - s.open) * (s.port.f - s.G * s.port.e)]

    report = check_components([Gas], domain="hydraulic", raise_on_failure=False)
    assert report.status("Gas", "dimensions") == {"ok"}, str(report)


def test_a_domain_whose_effort_times_flow_is_no_power_is_caught():
    bondflow.register_domain(bondflow.Domain("notpower", ("x",), ("m",), ("y",), ("s",)))

    class Odd(bondflow.Component):
        __doc__ = DOC
        ports = (Power("port", "notpower"),)

        def equations(self, s):
            return [s.port.e]

    report = check_components([Odd], raise_on_failure=False)
    (f,) = [f for f in report.failures if f.check == "dimensions"]
    assert "port 'port': domain 'notpower': effort [m] times flow [s] is [length] * [time] (m*s), not a power: " \
           "expected [length] ** 2 * [mass] / [time] ** 3 (W)" in f.message


def test_a_function_of_the_authors_own_is_not_looked_into():
    class table(sympy.Function):  # a law of the author's own, printed as numpy's tanh
        def _numpycode(self, printer):
            return f"numpy.tanh({printer._print(self.args[0])})"

        def fdiff(self, argindex=1):
            return 1 - sympy.tanh(self.args[0]) ** 2

    class Tabled(bondflow.Component):
        __doc__ = DOC
        ports = (Power("port", "electrical"),)

        def equations(self, s):
            return [s.port.e - table(s.port.f)]

    report = check_components([Tabled], raise_on_failure=False, docs=False)
    (f,) = [f for f in report.findings if f.check == "dimensions"]
    assert f.status == "ok" and "not looked into: table(port.f)" in f.message


def test_the_jacobian_check_takes_one_side_on_a_kink_of_the_law_and_still_catches_a_wrong_slope():
    """A clamped resistor, e = R0 f for f > 0 and 0 below, at f = 0 exactly: its symbolic slope there is the
    lower branch's (0), the central difference averages the sides (R0 / 2); the backward difference
    agrees with the symbolic one, so the check passes. A slope that matches neither side is still caught."""
    import numpy as np

    import bondflow.testing as kit

    comp = el.NonlinearR(law="Piecewise((R0*f, f > 0), (0, True))", R0=2.0)
    k, _ = kit._kernel(comp)
    t, V, D, P, M = kit._random_inputs(k, comp, np.random.default_rng(0), 4)
    f_row = next(i for i, lv in enumerate(k.local) if lv.name.endswith("f"))
    V[f_row] = 0.0  # every point on the kink
    problems, J = kit._check_jacobian(k, (t, V, D, P, M), 1e-5)
    assert problems == [] and np.allclose(J[0, f_row], 0.0)

    good = k.jacobian
    k.jacobian = lambda *a: good(*a) + 0.6  # slope 0.6 at the kink: neither 0 (below) nor 2 (above)
    problems, _ = kit._check_jacobian(k, (t, V, D, P, M), 1e-5)
    assert len(problems) == 1 and "finite difference" in problems[0]
