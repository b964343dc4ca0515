"""``bondflow run``, ``bondflow check`` and ``bondflow describe``: scenes from the command line.

Exit codes: 0 the run finished (or an event stopped it), or the scene is valid;
1 the simulation failed (the results up to the failure are kept on disk);
2 a bad scene or bad usage (the message names the file and line, or the output directory);
3 an internal error of bondflow (a bug: please report it);
130, 143, 129 interrupted by Ctrl-C (SIGINT), SIGTERM or SIGHUP: 128 + the signal's number (the results up
to then are kept, complete and readable).
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from pathlib import Path
from typing import Any

EXIT_OK, EXIT_FAILED, EXIT_BAD_SCENE, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
#: stdout was closed by its reader (128 + SIGPIPE, as a process killed by it)
EXIT_BROKEN_PIPE = 141
#: how many events `bondflow run` lists (the rest are in the results)
EVENTS_SHOWN = 4


def add_parser(subparsers: Any) -> None:
    run = subparsers.add_parser("run", help="simulate a scene and write its outputs",
                                description="Simulate a scene file; write the recorded outputs (CSV with units, "
                                            ".npz, PNG plots) as they are computed; print a summary.",
                                epilog=__doc__.split("\n\n", 1)[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    run.add_argument("scene", help="the scene file (TOML)")
    run.add_argument("-o", "--out", help="output directory (default: <scene name>-results in the current directory)")
    run.add_argument("--t-end", help="end time overriding the scene's, e.g. '2 s' or 0.5")
    run.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                     help="set a parameter or initial value by dotted path, e.g. --set r.R='2 kohm' (repeatable)")
    run.add_argument("--no-plot", action="store_true", help="do not write PNG plots")
    run.add_argument("--no-csv", action="store_true", help="do not write the CSV file")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.add_argument("-q", "--quiet", action="store_true", help="print only errors and the final status line")
    run.set_defaults(func=cmd_run)

    check = subparsers.add_parser("check", help="validate a scene without simulating it",
                                  description="Read, build and compile a scene and resolve its outputs, without "
                                              "simulating. Exit 0 if valid, 2 with the error otherwise.")
    check.add_argument("scene", help="the scene file (TOML)")
    check.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", help="as for run")
    check.add_argument("--t-end", help="end time overriding the scene's, as for run")
    check.set_defaults(func=cmd_check)

    describe = subparsers.add_parser("describe", help="print what a scene compiles to",
                                     description="Print the compiled structure of a scene: components and their "
                                                 "effects, plugins imported, variables by kind, equations and "
                                                 "which component each came from, the structural index.")
    describe.add_argument("scene", help="the scene file (TOML)")
    describe.add_argument("--limit", type=int, default=400, help="show at most this many variables of each kind "
                                                                 "and equations (default 400)")
    describe.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", help="as for run")
    describe.set_defaults(func=cmd_describe)


def _err(msg: str) -> None:
    print(f"error: {msg}", file=sys.stderr)


def _guard(func):
    """Scene errors as one line and exit 2; anything unexpected as an internal error (exit 3)."""

    def wrapped(args: argparse.Namespace) -> int:
        from ..scenes import SceneError, interrupts

        try:
            with interrupts.interrupt_on_signals():  # SIGTERM and SIGHUP as Ctrl-C
                return func(args)
        except SceneError as exc:
            _err(str(exc))
            return EXIT_BAD_SCENE
        except KeyboardInterrupt as exc:  # (outside the solver, which keeps its results and returns)
            signum = getattr(exc, "signum", None)
            result = getattr(exc, "result", None)
            if result is not None and result.out is not None:
                _err(f"interrupted by {interrupts.describe(signum)} while the outputs were written; they are "
                     f"complete (status {result.status}) in {result.out.path}")
            elif getattr(exc, "out_dir", None) is not None:
                _err(f"interrupted by {interrupts.describe(signum)} before the first output time; {exc.out_dir} "
                     f"holds this run's manifest and no results")
            else:
                _err(f"interrupted by {interrupts.describe(signum)} before the simulation started; nothing was "
                     f"written")
            return interrupts.exit_code(signum)
        except BrokenPipeError:  # (the reader went away: `bondflow describe scene.toml | head`)
            try:
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            except (OSError, ValueError):
                pass
            return EXIT_BROKEN_PIPE
        except Exception as exc:  # noqa: BLE001 - a bug must still end with a readable message
            _err(f"internal error in bondflow while handling {args.scene}: {type(exc).__name__}: {exc}")
            if os.environ.get("BONDFLOW_DEBUG"):
                traceback.print_exc()
            else:
                print("  (this is a bug in bondflow; set BONDFLOW_DEBUG=1 for the traceback and please report it)",
                      file=sys.stderr)
            return EXIT_INTERNAL

    return wrapped


def _load(args: argparse.Namespace):
    from ..scenes import SceneError, load
    from ..scenes.run import literal

    scene = load(args.scene)
    for item in args.set:
        path, eq, value = item.partition("=")
        if not eq or not path.strip():
            raise SceneError(args.scene, None, f"--set {item!r}: expected PATH=VALUE, e.g. --set r.R='2 kohm'")
        scene.spec.parameters[path.strip()] = (literal(value), ("--set",))
    return scene


def _t_end(args: argparse.Namespace) -> float | None:
    from ..scenes import SceneError
    from ..scenes.run import literal
    from ..validation import SettingError, time_value

    if getattr(args, "t_end", None) is None:
        return None
    try:
        t = time_value(literal(args.t_end), "--t-end")
    except SettingError as exc:
        raise SceneError(args.scene, None, str(exc)) from None
    if not t > 0:
        raise SceneError(args.scene, None, f"--t-end must be positive, got {args.t_end!r}")
    return t


@_guard
def cmd_check(args: argparse.Namespace) -> int:
    scene = _load(args)
    t_end = _t_end(args)
    plan = scene.check(t_end)
    dae = scene.dae
    counts = {k: int((dae.kinds == k).sum()) for k in (0, 1, 2)}
    sweep = ""
    sw = scene.spec.sweep
    if sw is not None and (sw.vary or sw.variants):  # every value of its members checked too
        import copy

        from ..sweeps.run import prepare_sweep

        splan, _, _ = prepare_sweep(scene, copy.deepcopy(sw), t_end)
        sweep = f", a sweep of {len(splan.members)} members"
    print(f"ok: {scene.file}: scene {scene.name!r}: {len(scene.built.leaves)} components, {dae.n} unknowns "
          f"({counts[0]} differential, {counts[1]} algebraic, {counts[2]} index-2), structural index {dae.index}, "
          f"{len(plan.names)} outputs{sweep}")
    return EXIT_OK


@_guard
def cmd_describe(args: argparse.Namespace) -> int:
    from ..scenes.describe import describe_scene

    scene = _load(args)
    scene.compile()
    print(describe_scene(scene, limit=max(1, args.limit)))
    return EXIT_OK


def _fmt_s(x: float) -> str:
    return f"{x * 1e3:.0f} ms" if x < 1 else f"{x:.2f} s"


@_guard
def cmd_run(args: argparse.Namespace) -> int:
    from ..scenes import interrupts
    from ..scenes.outdir import MANIFEST
    from ..scenes.run import ProgressBar

    scene = _load(args)
    t_end = _t_end(args)
    scene.check(t_end)
    out = Path(args.out) if args.out else Path(f"{scene.name}-results")
    bar = ProgressBar(sys.stderr) if not (args.no_progress or args.quiet) else None
    formats = ("npz",) if args.no_csv else ("csv", "npz")
    try:
        result = scene.run(out, t_end=t_end, progress=bar, formats=formats, plot=False if args.no_plot else None)
    finally:
        if bar is not None:
            bar.finish()
    res = result.results
    st = res.stats
    if not args.quiet:
        dae = scene.dae
        elim = getattr(dae, "stats", {}).get("elimination", {})
        reduced = f" ({elim['eliminated']:,} of {elim['unknowns_full']:,} eliminated)" if elim.get("chosen") else ""
        print(f"scene {scene.name!r} ({scene.file}): {len(scene.built.leaves)} components, {dae.n} unknowns{reduced}, "
              f"index {dae.index}; plugins: {', '.join(sorted(set(scene.built.providers.values())))}")
        print(f"build {_fmt_s(scene.build_s)} (read {_fmt_s(scene.read_s)}, construct {_fmt_s(scene.construct_s)}, "
              f"compile {_fmt_s(scene.compile_s)}); solve {_fmt_s(result.solve_s)}")
        print(f"solver: {st.get('steps', 0)} steps, {st.get('failed_steps', 0)} failed "
              f"({st.get('error_test_failures', 0)} error test, {st.get('convergence_failures', 0)} convergence), "
              f"{st.get('nre', 0)} residuals, {st.get('nje', 0)} Jacobians, {st.get('nlu', 0)} LU, "
              f"{st.get('newton_iters', 0)} Newton iterations, {st.get('events', 0)} events"
              + (f", {st.get('lu') or st['linear_solver']} LU" if st.get("linear_solver") else ""))
        if res.events:
            shown = "; ".join(f"{', '.join(e.names)} at {e.t:.6g} s" for e in res.events[:EVENTS_SHOWN])
            left = len(res.events) - EVENTS_SHOWN
            more = f"; ... {left} more (Results.events)" if left > 0 else ""
            print(f"events: {shown}{more}")
        if result.out is not None and result.out.moved_to is not None:
            print(f"moved the earlier run's outputs to {result.out.moved_to}")
        for f in result.files:
            extra = f" ({len(result.t)} rows x {1 + len(result.names)} columns)" if f.suffix == ".csv" else ""
            print(f"wrote {f}{extra}")
        if result.write_error is None:
            print(f"wrote {out / MANIFEST}")
    if result.write_error is not None:
        _err(f"the outputs could not all be written to {out}: {result.write_error}; the run ended with status "
             f"{res.status} ({result.message}); what was written is marked partial there")
        return EXIT_FAILED
    last = f"t = {result.t[-1]:.6g} s" if len(result.t) else "no output point"
    if res.status in ("success", "stopped"):
        print(f"{res.status}: {result.message}")
        return EXIT_OK
    names = ", ".join(f.name for f in result.files)
    if res.status == "interrupted":
        _err(f"{result.message}; the results up to then are kept in {out} ({names})")
        return interrupts.exit_code(result.signal)
    _err(f"simulation failed: {result.message}; results up to {last} are kept in {out} ({names})")
    return EXIT_FAILED
