"""Issue 26, start-up: what ``import bondflow``, ``bondflow --version``, ``bondflow plugins`` and a cached
``bondflow run`` import, each in a fresh interpreter (sys.modules); and the run's output expressions read
without sympy and pint give what the sympy and pint way gives. (benchmarks/startup.py times them.)"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
CORE = ROOT / "core"
HEAVY = ("sympy", "pint", "numpy", "scipy", "matplotlib")

PROBE = """
import json, sys
{body}
mods = sorted(sys.modules)
print(json.dumps(dict(heavy=sorted({{m.split(".")[0] for m in mods}} & {heavy}),
                      plugins=sorted(m for m in mods if m.startswith("bondflow_") and "." not in m),
                      extra=locals().get("extra"))))
"""


def probe(body: str, cache: Path | None = None, cwd: Path | None = None) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("BONDFLOW_")}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(CORE), env.get("PYTHONPATH")]))
    if cache is not None:
        env["BONDFLOW_CACHE_DIR"] = str(cache)
    code = PROBE.format(body=body, heavy=set(HEAVY))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=cwd, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_import_bondflow_imports_no_sympy_pint_numpy_or_plugin():
    out = probe("import bondflow\nextra = [bondflow.__version__, bondflow.API_VERSION]")
    assert out["heavy"] == [] and out["plugins"] == []
    assert out["extra"] == ["0.1.0", "1.0"]


def test_version_and_plugin_listings_import_no_sympy_pint_or_plugin():
    for args in (["--version"], ["plugins", "--names"], ["plugins"]):
        out = probe(f"""
import contextlib, io
from bondflow.cli import main
with contextlib.redirect_stdout(io.StringIO()) as buf:
    code = main({args!r})
extra = [code, buf.getvalue()[:400]]""")
        assert out["extra"][0] == 0, args
        assert out["heavy"] == [], (args, out["heavy"])  # not even numpy
        assert out["plugins"] == [], (args, out["plugins"])
    out = probe("""
import contextlib, io
from bondflow.cli import main
with contextlib.redirect_stdout(io.StringIO()) as buf:
    main(["--version"])
extra = buf.getvalue()""")
    assert out["extra"] == "bondflow 0.1.0\n"


def test_the_exports_are_the_same_names_read_lazily():
    import bondflow
    from bondflow import components, compile as compiler, units

    assert bondflow.Component is components.Component and bondflow.CompiledDAE is compiler.CompiledDAE
    assert bondflow.ureg is units.ureg is units._registry()  # one registry, built once
    assert set(bondflow.__all__) <= set(dir(bondflow))
    assert bondflow.elements.C.__name__ == "C"  # a submodule as an attribute, as before
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        bondflow.nope  # noqa: B018


RUN = """
import contextlib, io, csv
from bondflow.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    code = main(["run", {scene!r}, "--no-plot", "-q", "--out", {out!r}])
rows = list(csv.reader(open({csv!r})))
extra = [code, rows[0], rows[-1]]
"""


@pytest.fixture(scope="module")
def kernel_cache(tmp_path_factory):
    """A disk cache shared by this module's runs (the first run derives the RC circuit's kernels)."""
    return tmp_path_factory.mktemp("cache")


def test_a_cached_run_imports_no_sympy_pint_or_plugin(tmp_path, kernel_cache):
    """The rc_circuit example: values with units (5 V, 1 kohm, 1 uF), an output expression with a unit."""
    scene = str(ROOT / "examples" / "rc_circuit.toml")
    body = RUN.format(scene=scene, out=str(tmp_path / "out"), csv=str(tmp_path / "out" / "rc_circuit.csv"))
    first = probe(body, cache=kernel_cache)  # derives and caches the kernels: sympy
    assert "sympy" in first["heavy"]
    out = probe(body, cache=kernel_cache)
    assert out["extra"][0] == 0
    assert "sympy" not in out["heavy"] and "pint" not in out["heavy"], out["heavy"]
    assert out["plugins"] == []
    header, last = out["extra"][1], out["extra"][2]
    assert header == first["extra"][1] == ["t [s]", "capacitor.port.e [V]", "resistor.port.f [A]", "capacitor.q [C]",
                                           "P_resistor [W]"]
    assert [float(x) for x in last] == pytest.approx([float(x) for x in first["extra"][2]], rel=1e-12)
    t, v, i, q, p = map(float, last)
    assert p == pytest.approx((5.0 - v) * i, rel=1e-9)  # (the resistor's voltage is the source's minus the C's)


def test_sympy_and_pint_come_when_an_expression_or_a_value_needs_them(tmp_path, kernel_cache):
    """What the fast way does not read (Max, a unit in feet) takes the sympy and pint way, in the same run."""
    text = (ROOT / "examples" / "rc_circuit.toml").read_text()
    text = text.replace('expressions = { P_resistor = "resistor.port.e * resistor.port.f" }',
                        'expressions = { P_resistor = "resistor.port.e * resistor.port.f", '
                        'i_pos = "Max(resistor.port.f, 0)" }').replace('R = "1 kohm"', 'R = "1000 ohm"')
    (tmp_path / "rc.toml").write_text(text)
    body = RUN.format(scene=str(tmp_path / "rc.toml"), out=str(tmp_path / "out"), csv=str(tmp_path / "out" / "rc_circuit.csv"))
    probe(body, cache=kernel_cache)  # (in case this test runs alone: the kernels)
    out = probe(body + "\nextra.append(sorted(m for m in ('sympy', 'pint') if m in sys.modules))", cache=kernel_cache)
    assert out["extra"][3] == ["pint", "sympy"]  # (Max: the slow way, sympy for the function and pint for its unit)
    assert out["extra"][1][-1] == "i_pos [A]"


TAU = "(resistor.R * capacitor.C)"
EXPRESSIONS = ["resistor.port.e * resistor.port.f", "capacitor.q / capacitor.C", f"exp(-t / {TAU})",
               "sqrt(abs(resistor.port.f))", "capacitor.port.e ** 2 * capacitor.C / 2", "resistor.R * resistor.port.f**2",
               "2*pi*t", "-capacitor.q + capacitor.C * resistor.port.e", f"cos(t / {TAU}) * capacitor.port.e", "t * resistor.port.f / capacitor.q",
               "(capacitor.port.e - resistor.port.e) / resistor.R", "tanh(capacitor.port.e / resistor.port.e)", f"log(1 + t / {TAU})",
               "capacitor.port.e ** 0.5", "resistor.port.f ** -1", "3 * capacitor.q / capacitor.C + 2 * capacitor.port.e"]


def _plan_columns(expressions: list[str], fast: bool):
    from bondflow import scenes
    from bondflow.scenes import outputs

    text = (ROOT / "examples" / "rc_circuit.toml").read_text().split("[outputs]")[0]
    exprs = ", ".join(f'e{k} = "{e}"' for k, e in enumerate(expressions))
    scene = scenes.loads(text + f'[outputs]\nrecord = ["capacitor.q"]\nexpressions = {{ {exprs} }}\n')
    dae = scene.compile()
    real = outputs._fast_column
    if not fast:
        outputs._fast_column = lambda *a: None
    try:
        plan = scene.outputs()
    finally:
        outputs._fast_column = real
    res = dae.simulate(0.003, rtol=1e-8, atol=1e-12)
    rows = res.y[:, plan.needed]
    with np.errstate(invalid="ignore"):
        return plan, plan.columns_of(res.t, rows)


def test_the_fast_way_gives_the_slow_ways_columns_and_units():
    fast_plan, fast = _plan_columns(EXPRESSIONS, fast=True)
    slow_plan, slow = _plan_columns(EXPRESSIONS, fast=False)
    assert all(isinstance(c.symbolic, __import__("bondflow.scenes.outputs", fromlist=["_LazySymbolic"])._LazySymbolic)
               for c in fast_plan.columns[1:])  # (each one took the fast way)
    assert fast_plan.units == slow_plan.units
    assert fast_plan.units[1:7] == ["W", "V", "", "A**0.5", "J", "W"]
    assert np.allclose(fast, slow, rtol=1e-13, atol=1e-300, equal_nan=True)  # (t i / q is 0/0 at t = 0 both ways)
    # the analysis's symbolic form, made when asked for
    import sympy

    for cf, cs in zip(fast_plan.columns[1:], slow_plan.columns[1:]):
        (ef, af), (es, as_) = tuple(cf.symbolic), tuple(cs.symbolic)
        assert [a.name for a in af] == [a.name for a in as_]
        assert sympy.simplify(ef - es) == 0


@pytest.mark.parametrize("expr", ["Max(resistor.port.f, 0)", "log(-1) * t", "t / (resistor.R - 1000)",
                                  "resistor.port.e + resistor.port.f", "asin(t)", "1e400 * t", "t ^ 2",
                                  "resistor.port.f ** t"])
def test_what_the_fast_way_doubts_takes_the_slow_way(expr):
    from bondflow import scenes
    from bondflow.scenes import outputs

    text = (ROOT / "examples" / "rc_circuit.toml").read_text().split("[outputs]")[0]
    scene = scenes.loads(text + f'[outputs]\nexpressions = {{ e = "{expr}" }}\n')
    dae = scene.compile()
    spec = scene.spec.outputs.expressions[0]
    assert outputs._fast_column(spec, dae, lambda n, p, w: ([dae.lookup(n)], dae.units[dae.lookup(n)[0]]), lambda i: 0) is None
