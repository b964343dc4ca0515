"""What the scene layer costs: reading, constructing and compiling RC-ladder scenes of N stages, in-process.

Two ways of writing the ladder, generated text in the format of docs/scene-format.md:

- ``word``: a word model ``Stage`` (a 1-junction, a 0-junction, an R and a C) instantiated N times and
  chained between a source and a load (the layout of examples/rc_ladder.toml);
- ``flat``: every component and bond a line of its own (:func:`benchmarks.scaling.flat_scene`, the
  model of :func:`bondflow_testset.rc_ladder_bond_graph.rc_ladder_model`).

Phases, medians of repeated runs in one process:

- tomllib: ``tomllib.loads`` of the text;
- schema: the shape check of the parsed tables (:func:`bondflow.scenes.schema.parse_scene` less tomllib);
- construct: the checked scene to a :class:`bondflow.Model` (type lookup, units, effects, connections);
- compile: :meth:`Model.compile` (the core; the same cost as for a model built in Python);
- line map: the scan of the text for key lines, which only an error asks for (the first
  :meth:`LineMap.line` call; a valid scene is never scanned).

The floor of "construct" is the same ladder built in Python with the same classes (4 components per
stage, the same bonds), so the difference is the scene layer's own cost.

Run: ``python benchmarks/scene_scaling.py`` (writes benchmarks/reports/scene_scaling.md).
"""

from __future__ import annotations

import os
import platform
import statistics
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

import bondflow.scenes as scenes
from bondflow import Model, One, Zero
from bondflow.elements import C, R, SE
from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model
from bondflow.scenes.lines import LineMap

try:
    from benchmarks.scaling import flat_scene
except ImportError:  # run as a script from benchmarks/
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from benchmarks.scaling import flat_scene

SIZES = (100, 1000, 10000)
REPEATS = {100: 7, 1000: 5, 10000: 3}
HEAD = """\
[models.Stage]
parameters = { R = "1 kohm", C = "1 uF" }
ports = { inlet = "series", outlet = "node" }
[models.Stage.components]
series = { type = "One" }
node = { type = "Zero" }
r = { type = "R", R = "$R" }
c = { type = "C", C = "$C" }
[models.Stage.connections]
bonds = ["series -> r.port", "series -> node", "node -> c.port"]
"""


def scene_text(n: int) -> str:
    """The ladder of ``n`` word-model stages between a source and a load."""
    lines = [HEAD, "[components]", 'source = { type = "SE", E = "1 V", domain = "electrical" }']
    lines += [f's{i} = {{ type = "Stage" }}' for i in range(1, n + 1)]
    lines += ['load = { type = "R", R = "10 kohm" }', "[connections]", "bonds = [", '    "source.port -> s1.inlet",']
    lines += [f'    "s{i}.outlet -> s{i + 1}.inlet",' for i in range(1, n)]
    lines += [f'    "s{n}.outlet -> load.port",', "]", "[simulation]", 't_end = "1 ms"']
    return "\n".join(lines) + "\n"


def python_model(n: int) -> Model:
    """The word-model ladder built through the Python API."""
    m = Model("ladder")
    m.add("source", SE(E=1.0, domain="electrical"))
    prev = m.source.port
    for i in range(1, n + 1):
        st = m.add(f"s{i}", Model())
        series, node = st.add("series", One()), st.add("node", Zero())
        st.add("r", R(R=1e3))
        st.add("c", C(C=1e-6))
        st.connect(series, st.r.port)
        st.connect(series, node)
        st.connect(node, st.c.port)
        st.expose("inlet", series)
        st.expose("outlet", node)
        m.connect(prev, st.inlet)
        prev = st.outlet
    m.add("load", R(R=1e4))
    m.connect(prev, m.load.port)
    return m


def median_time(fn, k: int) -> float:
    out = []
    for _ in range(k):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return statistics.median(out)


def measure(kind: str, n: int) -> tuple:
    text = scene_text(n) if kind == "word" else flat_scene(n)
    python = python_model if kind == "word" else rc_ladder_model
    k = REPEATS[n]
    t_toml = median_time(lambda: tomllib.loads(text), k)
    t_read = median_time(lambda: scenes.loads(text), k)
    scene = scenes.loads(text)
    t_construct = median_time(scene.build, k)
    t_python = median_time(lambda: python(n), k)
    t_compile = median_time(lambda: scene.built.model.compile() if scene.build() is not None else None, k)
    t_compile -= t_construct  # the lambda rebuilds the model first (a model compiles once)
    t_lines = median_time(lambda: LineMap(text).line(("components",)), k)
    dae = scene.compile()
    return (kind, n, len(scene.built.leaves), dae.n, len(text) // 1024, t_toml, max(t_read - t_toml, 0.0),
            t_construct, t_python, max(t_compile, 0.0), t_lines)


def main() -> None:
    scenes.loads(scene_text(3)).compile()  # derive the kernels once (the cold compile is not the scene's cost)
    scenes.loads(flat_scene(200)).compile()
    load0 = os.getloadavg()[0]
    rows = [measure(kind, n) for kind in ("word", "flat") for n in SIZES]
    for r in rows:
        print(r, flush=True)
    out = Path(__file__).parent / "reports" / "scene_scaling.md"
    lines = ["# Scenes: what reading and building a scene file costs", "",
             f"Machine: {platform.machine()}, {os.cpu_count()} CPUs (shared), Python {sys.version.split()[0]}, numpy "
             f"{np.__version__}; {time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC, 1-minute load {load0:.1f} at "
             f"the start, {os.getloadavg()[0]:.1f} at the end. Script: benchmarks/scene_scaling.py (medians of 3 to 7 "
             f"runs, warm kernels).", "",
             "RC ladders of N stages (4 components each), generated in the scene format: as word-model instances "
             "(`word`) and with every component and bond a line (`flat`). The line map is the scan of the text "
             "that only an error asks for (a valid scene is not scanned).", "",
             "| scene | N stages | components | unknowns | file [KiB] | tomllib [s] | schema [s] | construct [s] | "
             "same model built in Python [s] | compile [s] | line map, on an error [s] |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]} | {r[5]:.4f} | {r[6]:.4f} | {r[7]:.4f} | "
                     f"{r[8]:.4f} | {r[9]:.4f} | {r[10]:.4f} |")
    for kind in ("word", "flat"):
        a, b = [r for r in rows if r[0] == kind][-2:]
        lines += ["", f"{kind}: from N = {a[1]:,} to {b[1]:,} ({b[1] / a[1]:.0f}x) tomllib grows {b[5] / a[5]:.1f}x, "
                      f"the schema {b[6] / max(a[6], 1e-9):.1f}x, construct {b[7] / a[7]:.1f}x. At N = {b[1]:,}, "
                      f"reading and constructing take {b[5] + b[6] + b[7]:.3f} s against {b[8]:.3f} s to build the "
                      f"same model in Python; tomllib is {b[5] / (b[5] + b[6] + b[7]):.0%} of it."]
    out.write_text("\n".join(lines) + "\n")
    print(out.read_text())


if __name__ == "__main__":
    main()
