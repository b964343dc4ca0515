"""What the scene layer costs: reading, constructing and compiling RC-ladder scenes of N word-model stages.

Each scene is generated text in the format of docs/scene-format.md: a word model ``Stage`` (a 1-junction,
a 0-junction, an R and a C) instantiated N times and chained between a source and a load (the layout of
examples/rc_ladder.toml). Phases, medians of repeated runs in one process:

- read: ``tomllib`` plus the line map that error messages use (:mod:`bondflow.scenes.lines`);
- construct: scene to :class:`bondflow.Model` (type lookup, units, effects, word models, connections);
- compile: :meth:`Model.compile` (the core; the same cost as for a model built in Python).

The floor of "construct" is the same ladder built in Python with the same classes
(4 components per stage, the same bonds), so the difference is the scene layer's own cost.

Run: ``python benchmarks/scene_scaling.py`` (writes benchmarks/reports/scene_scaling.md).
"""

from __future__ import annotations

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
from bondflow.scenes.lines import LineMap

SIZES = (10, 100, 1000, 5000)
REPEATS = {10: 7, 100: 5, 1000: 3, 5000: 3}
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
    lines = [HEAD, "[components]", 'source = { type = "SE", E = "1 V", domain = "electrical" }']
    lines += [f's{i} = {{ type = "Stage" }}' for i in range(1, n + 1)]
    lines += ['load = { type = "R", R = "10 kohm" }', "[connections]", "bonds = [", '    "source.port -> s1.inlet",']
    lines += [f'    "s{i}.outlet -> s{i + 1}.inlet",' for i in range(1, n)]
    lines += [f'    "s{n}.outlet -> load.port",', "]", "[simulation]", 't_end = "1 ms"']
    return "\n".join(lines) + "\n"


def python_model(n: int) -> Model:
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


def main() -> None:
    scenes.loads(scene_text(3)).compile()  # derive the kernels once (the cold compile is not the scene's cost)
    rows = []
    for n in SIZES:
        text = scene_text(n)
        k = REPEATS[n]
        t_toml = median_time(lambda: tomllib.loads(text), k)
        t_lines = median_time(lambda: LineMap(text), k)
        scene = scenes.loads(text)
        t_construct = median_time(scene.build, k)
        t_python = median_time(lambda: python_model(n), k)
        t_compile = median_time(lambda: scene.built.model.compile() if scene.build() is not None else None, k)
        t_compile -= t_construct  # the lambda rebuilds the model first (a model compiles once)
        dae = scene.compile()
        rows.append((n, len(scene.built.leaves), dae.n, len(text) // 1024, t_toml, t_lines, t_construct, t_python,
                     max(t_compile, 0.0)))
        print(rows[-1], flush=True)
    out = Path(__file__).parent / "reports" / "scene_scaling.md"
    lines = ["# Scenes: what reading and building a scene file costs", "",
             f"Machine: {platform.machine()}, Python {sys.version.split()[0]}, numpy {np.__version__}; "
             f"{time.strftime('%Y-%m-%d')}. Script: benchmarks/scene_scaling.py (medians of 3 to 7 runs, warm "
             f"kernels).", "",
             "RC ladders of N word-model stages (4 components each), generated in the scene format.", "",
             "| N stages | components | unknowns | file [KiB] | tomllib [s] | line map [s] | construct [s] | "
             "same model built in Python [s] | compile [s] |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]:.4f} | {r[5]:.4f} | {r[6]:.4f} | {r[7]:.4f} | "
                     f"{r[8]:.4f} |")
    first, last = rows[-2], rows[-1]
    ratio = last[0] / first[0]
    lines += ["", f"From N = {first[0]} to {last[0]} ({ratio:.0f}x): construct grows {last[6] / first[6]:.1f}x, the "
                  f"line map {last[5] / first[5]:.1f}x, tomllib {last[4] / first[4]:.1f}x.",
              f"At N = {last[0]}, reading and constructing the scene take "
              f"{(last[4] + last[5] + last[6]) / max(last[7], 1e-9):.1f} times as long as building the same model "
              f"in Python, and {(last[4] + last[5] + last[6]) / max(last[8], 1e-9):.1f} times the compile; the line "
              f"map costs {last[5] / max(last[4], 1e-9):.1f} times tomllib's own parse.",
              "", "Before string conversions were cached in bondflow.units.to_si, compiling the 5000-stage scene "
              "took 12.8 s (pint parsed \"1 kohm\" once per instance, about 0.5 ms a call)."]
    out.write_text("\n".join(lines) + "\n")
    print(out.read_text())


if __name__ == "__main__":
    main()
