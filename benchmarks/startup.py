"""Start-up cost of the ``bondflow`` command against importing numpy and scipy.sparse, in the same run.

    python benchmarks/startup.py                 # 15 rounds; writes benchmarks/reports/startup.md and .json
    python benchmarks/startup.py --rounds 31

Each round starts every command once, in a fresh process, in a shuffled order (so that the load of a
shared machine falls on all of them alike): the reference ``python -c "import numpy, scipy.sparse"``,
``bondflow --version``, ``bondflow plugins --names`` and ``bondflow run examples/rc_circuit.toml``
(``--no-plot -q``, into a temporary folder; its kernels cached by a first run that is not timed). Wall
times are measured around the process (``time.perf_counter``), CPU times (user + system) from
``resource.getrusage(RUSAGE_CHILDREN)``; the report gives medians and quartiles, and the ratios of the
medians to the reference's: targets 1.5x for ``--version`` and ``plugins --names``, 3x for the run
The load average (``os.getloadavg``) before and after is recorded: on a shared machine
the wall times of every command grow with it, the CPU times far less.

Python's bytecode cache is on, as it is where bondflow is installed: ``PYTHONDONTWRITEBYTECODE`` is
dropped and ``PYTHONPYCACHEPREFIX`` points at a temporary folder (so the checkout gets no
``__pycache__``), warmed by one untimed start of each command. ``--as-is`` keeps the caller's environment
(with ``PYTHONDONTWRITEBYTECODE=1`` every module of bondflow is compiled again at every start).

Each command's imports are listed too (``python -X importtime``): that sympy, pint and the plugins are
not among them is what the figures rest on (tests/core/test_startup.py asserts it).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPORTS = ROOT / "benchmarks" / "reports"
TARGETS = {"version": 1.5, "names": 1.5, "run": 3.0}


def bondflow_command() -> list[str]:
    """The installed ``bondflow`` script next to this interpreter (what a user runs), else ``-m bondflow.cli``."""
    script = Path(sys.executable).with_name("bondflow")
    return [str(script)] if script.exists() else [sys.executable, "-m", "bondflow.cli"]


def commands(out: str) -> dict[str, list[str]]:
    bf = bondflow_command()
    return {
        "numpy": [sys.executable, "-c", "import numpy, scipy.sparse"],
        "version": [*bf, "--version"],
        "names": [*bf, "plugins", "--names"],
        "run": [*bf, "run", str(ROOT / "examples" / "rc_circuit.toml"), "--no-plot", "-q", "--out", out],
    }


def timed(cmd: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(wall, cpu) seconds of one fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode:
        raise RuntimeError(f"{cmd} failed ({r.returncode}): {r.stderr}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def heavy_imports(cmd: list[str], env: dict[str, str]) -> list[str]:
    """The top-level packages of note a command imports (from ``-X importtime``)."""
    base = cmd if cmd[0] == sys.executable else [sys.executable, cmd[0], *cmd[1:]]
    r = subprocess.run([base[0], "-X", "importtime", *base[1:]], env=env, capture_output=True, text=True)
    names = {line.split("|")[-1].strip().split(".")[0] for line in r.stderr.splitlines() if line.startswith("import time:")}
    return sorted(n for n in names if n in ("numpy", "scipy", "sympy", "pint", "pluggy", "matplotlib")
                  or n.startswith("bondflow_"))


def quartiles(xs: list[float]) -> tuple[float, float, float]:
    q = statistics.quantiles(xs, n=4) if len(xs) > 1 else [xs[0]] * 3
    return q[0], statistics.median(xs), q[2]


def measure(rounds: int, seed: int = 0, as_is: bool = False) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("BONDFLOW_PLUGIN")}
    out = tempfile.mkdtemp(prefix="bondflow-startup-")
    if not as_is:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = os.path.join(out, "pycache")
    try:
        cmds = commands(os.path.join(out, "run"))
        for cmd in cmds.values():  # kernels derived and cached, bytecode written (not timed)
            timed(cmd, env)
        load_before = os.getloadavg()
        uptime_before = _uptime()
        samples: dict[str, dict[str, list[float]]] = {k: {"wall": [], "cpu": []} for k in cmds}
        rng = random.Random(seed)
        for _ in range(rounds):
            order = list(cmds)
            rng.shuffle(order)
            for k in order:
                wall, cpu = timed(cmds[k], env)
                samples[k]["wall"].append(wall)
                samples[k]["cpu"].append(cpu)
        load_after = os.getloadavg()
        imports = {k: heavy_imports(c, env) for k, c in cmds.items()}
    finally:
        shutil.rmtree(out, ignore_errors=True)
    return {"rounds": rounds, "samples": samples, "imports": imports, "load_before": load_before,
            "load_after": load_after, "uptime_before": uptime_before, "uptime_after": _uptime(),
            "when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "python": platform.python_version(),
            "bytecode_cache": not as_is or not os.environ.get("PYTHONDONTWRITEBYTECODE"),
            "machine": f"{platform.machine()}, {os.cpu_count()} cores", "commands": {k: " ".join(Path(c[0]).name
                                                                                             if i == 0 else c
                                                                                             for i, c in enumerate(v))
                                                                                    for k, v in cmds.items()}}


def _uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "load average: " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


LABELS = {"numpy": '`python -c "import numpy, scipy.sparse"` (reference)', "version": "`bondflow --version`",
          "names": "`bondflow plugins --names`", "run": "`bondflow run examples/rc_circuit.toml` (no plot, kernels cached)"}


def report(data: dict) -> str:
    s = data["samples"]
    ref = {m: statistics.median(s["numpy"][m]) for m in ("wall", "cpu")}
    rows = []
    verdicts = []
    for k in ("numpy", "version", "names", "run"):
        q1w, mw, q3w = quartiles(s[k]["wall"])
        q1c, mc, q3c = quartiles(s[k]["cpu"])
        rw, rc = mw / ref["wall"], mc / ref["cpu"]
        target = TARGETS.get(k)
        verdict = "" if target is None else ("met" if rw <= target else f"**missed** ({rw:.2f}x > {target}x)")
        if target is not None:
            verdicts.append((k, rw, rc, target))
        rows.append(f"| {LABELS[k]} | {mw * 1e3:.0f} ({q1w * 1e3:.0f}-{q3w * 1e3:.0f}) | {rw:.2f}x | "
                    f"{mc * 1e3:.0f} ({q1c * 1e3:.0f}-{q3c * 1e3:.0f}) | {rc:.2f}x | "
                    f"{'' if target is None else f'<= {target}x'} | {verdict} | {', '.join(data['imports'][k]) or '-'} |")
    lb, la = data["load_before"], data["load_after"]
    missed = [v for v in verdicts if v[1] > v[3]]
    lines = [
        "# Start-up: the bondflow command against importing numpy and scipy.sparse",
        "",
        f"`python benchmarks/startup.py --rounds {data['rounds']}{' --also-as-is' if 'as_is' in data else ''}`, "
        f"{data['when']}; Python {data['python']}, "
        f"{data['machine']}. Each of {data['rounds']} rounds started every command once, in a fresh process, in a "
        f"shuffled order; the run's kernels were cached by a first, untimed run"
        + ("; Python's bytecode cache on (as where bondflow is installed)." if data["bytecode_cache"] else
           "; Python's bytecode cache off (PYTHONDONTWRITEBYTECODE: every module compiled at every start)."),
        "",
        f"Load average (1, 5, 15 min) before: {lb[0]:.2f}, {lb[1]:.2f}, {lb[2]:.2f}; after: {la[0]:.2f}, {la[1]:.2f}, "
        f"{la[2]:.2f} (`uptime` before: `{data['uptime_before']}`). The machine is shared with other engineers' "
        f"tests: with a load above its {os.cpu_count()} cores every process waits for a core, and wall times "
        f"grow with the load; CPU times (user + system) grow far less.",
        "",
        "| command | wall ms, median (quartiles) | wall vs reference | CPU ms, median (quartiles) | CPU vs reference "
        "| target (wall) | | imports of note |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
        *rows,
        "",
    ]
    if missed:
        lines.append("Missed: " + "; ".join(f"{LABELS[k]} at {rw:.2f}x wall ({rc:.2f}x CPU) against {t}x"
                                            for k, rw, rc, t in missed) + ". " + _why(data))
    else:
        lines.append("Every target is met in wall time (and in CPU time: "
                     + ", ".join(f"{k} {rc:.2f}x" for k, _, rc, _ in verdicts) + ").")
    lines += ["", "What each command imports is the reason: `--version` and `plugins --names` import neither numpy nor "
              "sympy nor pint nor any plugin (`import bondflow` reads its exports on first use, PEP 562; the plugin "
              "manager reads entry-point metadata); the run imports numpy and scipy (the solver), the core's "
              "components, no sympy (its kernels come from the disk cache as generated modules; its output "
              "expression is read by Python's parser and its units by `bondflow.si`) and no pint (its values are "
              "SI units `bondflow.si` reads). tests/core/test_startup.py asserts these imports in subprocesses.", ""]
    return "\n".join(lines)


def _why(data: dict) -> str:
    lb = data["load_before"][0]
    return (f"The load average was {lb:.2f} on {os.cpu_count()} cores when the rounds began; rerun on a quiet machine "
            f"to separate the waiting from the work (the CPU ratios above).")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--out", type=Path, default=REPORTS / "startup.md")
    ap.add_argument("--as-is", action="store_true", help="keep the caller's environment (bytecode cache as it is)")
    ap.add_argument("--also-as-is", action="store_true",
                    help="then measure again in the caller's environment and add that table to the report")
    args = ap.parse_args(argv)
    data = measure(args.rounds, as_is=args.as_is)
    if args.also_as_is and not args.as_is:
        data["as_is"] = measure(args.rounds, as_is=True)
    text = report(data)
    if "as_is" in data:
        other = report(data["as_is"]).split("\n\n")
        table = next(part for part in other if part.startswith("| command"))
        text += ("\n## In the caller's environment\n\nThe same rounds again with the environment as it was"
                 + (" (PYTHONDONTWRITEBYTECODE=1 here: no bytecode cache, so every module of bondflow is compiled "
                    "from source at every start)" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "")
                 + f"; load average before {data['as_is']['load_before'][0]:.2f}, after "
                 f"{data['as_is']['load_after'][0]:.2f}:\n\n{table}\n")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    args.out.with_suffix(".json").write_text(json.dumps(data, indent=1))
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
