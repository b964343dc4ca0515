"""``bondflow sweep``: run a scene for many parameter values (its ``[sweep]`` table and/or the options).

Exit codes: 0 every member succeeded; 1 some members failed (each is recorded in sweep.csv with its message
and values, the others ran); 2 a bad scene, sweep or option (the message names the line or the option);
3 an internal error; 130, 143, 129 interrupted by Ctrl-C (SIGINT), SIGTERM or SIGHUP: the members that
finished are kept, and the same command resumes the sweep.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from .scene_commands import EXIT_BAD_SCENE, EXIT_FAILED, EXIT_OK, _err, _guard, _load, _t_end


def add_parser(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "sweep", help="run a scene for many parameter values (grid, zipped, random samples)",
        description="Run a scene for many values of its parameters and initial values: lists, ranges "
                    "(linear or logarithmic, with units) in a full grid or zipped, random samples (uniform, "
                    "normal, log-normal; random, Latin hypercube or Sobol), structural variants; on this "
                    "process, all cores or a Dask cluster. The scene's [sweep] table and the options add up "
                    "(an option's path replaces the table's). Writes sweep.csv, sweep.npz, sweep.png and each "
                    "member's result under members/; run the same command again to resume.",
        epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene", help="the scene file (TOML)")
    p.add_argument("--vary", action="append", default=[], metavar="PATH=VALUES",
                   help="values of a parameter or initial value: a list '1 kohm, 2 kohm', a range "
                        "'1 kN/m .. 100 kN/m, 21, log' or a distribution 'normal 5 %%' (repeatable)")
    p.add_argument("--zip", action="store_true", help="the i-th value of each varied path (default: every "
                                                       "combination)")
    p.add_argument("--samples", type=int, help="how many random samples to draw")
    p.add_argument("--sampling", choices=("random", "lhs", "sobol"), help="how to draw them (default random)")
    p.add_argument("--seed", type=int, help="the random seed")
    p.add_argument("--variant", action="append", default=[], metavar="NAME=EFFECTS",
                   help="a structural variant: 'flexible=on flexible', 'rigid=off flexible' (repeatable)")
    p.add_argument("--summary", action="append", default=[], metavar="[NAME=]STAT(OUTPUT)",
                   help="a scalar output of each member: final, initial, min, max, peak, mean, rms, ptp, tmax, "
                        "tmin of a recorded output or variable, over all output times or a window, e.g. "
                        "'w=final(J.port.f)', 'ptp(u.y, 0.1 s .. 0.2 s)' (repeatable)")
    p.add_argument("--series", action="store_true", help="keep each member's time series")
    p.add_argument("--timeout", metavar="TIME", help="give up a member after this long, e.g. '60 s'")
    p.add_argument("--executor", choices=("serial", "processes", "dask"),
                   help="where the members run (default processes; dask with --scheduler)")
    p.add_argument("--workers", type=int, help="worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a dask.distributed scheduler, e.g. tcp://host:8786 "
                                                          "(default: a LocalCluster)")
    p.add_argument("--batch", choices=("auto", "on", "off"),
                   help="integrate the members of a small model without events together (default auto)")
    p.add_argument("--plot-against", metavar="PATH", help="the varied path on the x axis of sweep.png")
    p.add_argument("-o", "--out", help="output directory (default: <scene name>-sweep)")
    p.add_argument("--t-end", help="end time overriding the scene's")
    p.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", help="as for run")
    p.add_argument("--no-resume", action="store_true", help="run every member again")
    p.add_argument("--no-plot", action="store_true", help="do not write sweep.png")
    p.add_argument("--no-progress", action="store_true", help="no progress line")
    p.add_argument("-q", "--quiet", action="store_true", help="print only errors and the final line")
    p.set_defaults(func=cmd_sweep)


def _split(item: str, option: str, scene: str) -> tuple[str, str]:
    from ..sweeps import SweepError

    path, eq, value = item.partition("=")
    if not eq or not path.strip():
        raise SweepError(scene, None, f"{option} {item!r}: expected NAME=VALUE")
    return path.strip(), value


def spec_of(args: argparse.Namespace, scene: Any) -> Any:
    """The sweep of the scene's [sweep] table with the options added (errors name the option)."""
    import copy

    from ..sweeps import SweepError, SweepSpec, Where
    from ..sweeps import spec as sp

    spec = copy.deepcopy(scene.spec.sweep) if scene.spec.sweep is not None else SweepSpec()
    given = {}
    for item in args.vary:
        path, value = _split(item, "--vary", args.scene)
        given[path] = sp.parse_vary(path, value, Where(f"--vary {item}", args.scene))
    spec.vary = [v for v in spec.vary if v.path not in given] + list(given.values())
    if args.zip:
        spec.mode, spec.where_mode = "zip", Where("--zip", args.scene)
    if args.samples is not None:
        if args.samples < 1:
            raise SweepError(args.scene, None, f"--samples must be >= 1, got {args.samples}")
        spec.samples, spec.where_samples = args.samples, Where(f"--samples {args.samples}", args.scene)
    if args.sampling:
        spec.sampling = args.sampling
    if args.seed is not None:
        spec.seed = args.seed
    if args.variant:
        spec.variants = []
        for item in args.variant:
            name, value = _split(item, "--variant", args.scene)
            spec.variants.append(sp.parse_variant(name, value, Where(f"--variant {item}", args.scene)))
    if args.summary:
        spec.summary = []
        for item in args.summary:
            name, eq, text = item.partition("=")
            if not eq:
                name, text = "", item
            spec.summary.append(sp.parse_summary(name.strip() or None, text, Where(f"--summary {item}", args.scene)))
    if args.series:
        spec.series = True
    if args.timeout:
        from ..scenes.run import literal

        spec.timeout = sp.timeout_value(literal(args.timeout), Where(f"--timeout {args.timeout}", args.scene))
    if args.workers is not None:
        spec.workers = sp.workers_value(args.workers, Where(f"--workers {args.workers}", args.scene))
    if args.batch:
        spec.batch = args.batch
    if not spec.vary and not spec.variants:
        raise SweepError(args.scene, None, "nothing to sweep: give --vary PATH=VALUES (or --variant), or a "
                                           "[sweep.vary] table in the scene")
    return spec


@_guard
def cmd_sweep(args: argparse.Namespace) -> int:
    from ..scenes import interrupts
    from ..sweeps import SweepProgress, run_sweep

    scene = _load(args)
    t_end = _t_end(args)
    spec = spec_of(args, scene)
    out = Path(args.out) if args.out else Path(f"{scene.name}-sweep")
    bar = SweepProgress(sys.stderr) if not (args.no_progress or args.quiet) else None
    executor = args.executor or ("dask" if args.scheduler else None)
    try:
        try:
            result = run_sweep(scene, spec, executor=executor, scheduler=args.scheduler, out=out, t_end=t_end,
                               progress=bar, plot=not args.no_plot, resume=not args.no_resume,
                               plot_against=args.plot_against)
        except ImportError as exc:  # (the dask executor without its extra)
            _err(str(exc))
            return EXIT_BAD_SCENE
    except KeyboardInterrupt as exc:
        if bar is not None:
            bar.finish()
        result = getattr(exc, "result", None)
        if result is None:
            raise
        _err(f"{result.sweep_message}; the summary is in {out} (sweep.csv); run the same command again to resume")
        return interrupts.exit_code(result.signal)
    finally:
        if bar is not None:
            bar.finish()
    counts = result.counts
    if not args.quiet:
        print(f"scene {scene.name!r} ({scene.file}): {len(result)} members of {', '.join(result.paths) or 'variants'}"
              f" on {result.executor}; compiled {result.compiles} time{'s' if result.compiles != 1 else ''}"
              + (f"; {result.resumed} resumed" if result.resumed else ""))
        print("members: " + ", ".join(f"{n} {s}" for s, n in sorted(counts.items())) +
              f"; {result.wall_total_s:.2f} s")
        for f in result.files:
            print(f"wrote {f}")
    failed = [i for i, s in enumerate(result.status) if s not in ("success", "stopped")]
    for i in failed[:3]:
        _err(f"member {i} ({', '.join(f'{p}={v:g}' for p, v in zip(result.paths, result.values[i]))}): "
             f"{result.status[i]}: {result.message[i]}")
    if failed:
        _err(f"{len(failed)} of {len(result)} members failed (sweep.csv says why)")
        return EXIT_FAILED
    print(f"success: {result.sweep_message}")
    return EXIT_OK
