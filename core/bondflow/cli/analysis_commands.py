"""``bondflow modes`` and ``bondflow bode``: linear analysis of a scene from the command line.

Both linearise the compiled scene at an operating point (``--at``): ``initial``
(the consistent initial state, the default), ``steady`` (a rest state found by
Newton's method) or a time (``--at "0.5 s"``: the state a run of the scene
reaches then, with the scene's tolerances). See docs/user-guide.md, section 9.

Exit codes as for ``bondflow run``: 0 done; 1 no operating point of the kind
asked for (no steady state, a run that failed before the time); 2 a bad scene,
input, output or option; 3 an internal error.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path
from typing import Any

from .scene_commands import EXIT_BAD_SCENE, EXIT_FAILED, EXIT_OK, _err, _guard, _load

#: rows of the frequency table that ``bondflow bode`` prints (the CSV has them all)
BODE_ROWS_SHOWN = 9


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="the scene file (TOML)")
    p.add_argument("--at", default="initial", metavar="WHEN",
                   help="operating point: 'initial' (default), 'steady', or a time of a run, e.g. '0.5 s'")
    p.add_argument("-o", "--out", help="output directory (default: <scene name>-modes or <scene name>-bode)")
    p.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="set a parameter or initial value by dotted path (repeatable), as for run")
    p.add_argument("--no-plot", action="store_true", help="do not write the PNG")
    p.add_argument("-q", "--quiet", action="store_true", help="print only errors and the files written")


def add_parser(subparsers: Any) -> None:
    modes = subparsers.add_parser(
        "modes", help="natural frequencies, damping and mode shapes of a scene",
        description="Linearise a scene at an operating point and print its lowest modes: eigenvalue, natural "
                    "and damped frequency [Hz], damping ratio, largest components. Writes <name>_modes.csv, "
                    "<name>_shapes.csv (each mode over the differential variables) and, for planar models "
                    "(bodies, beams), <name>_shapes.png.",
        epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    _common(modes)
    modes.add_argument("--count", type=int, default=6, metavar="K", help="how many modes (default 6)")
    modes.add_argument("--method", choices=("auto", "dense", "sparse"), default="auto",
                       help="every eigenvalue of the reduced state space (dense), or the lowest K by shift-invert "
                            "Arnoldi on the sparse descriptor form (sparse); auto: dense up to 1500 states")
    modes.add_argument("--zero-hz", type=float, default=None, metavar="F",
                       help="modes below F Hz count as zero modes (rigid-body motions, integrators); default 1e-6, "
                            "0 keeps every mode")
    modes.set_defaults(func=cmd_modes)

    bode = subparsers.add_parser(
        "bode", help="frequency response of a scene from one input to one output",
        description="Linearise a scene and write the frequency response of OUTPUT to INPUT: magnitude (in the "
                    "output's unit per the input's) and phase, as <name>_bode.csv and a Bode plot <name>_bode.png.",
        epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    _common(bode)
    bode.add_argument("--input", required=True, metavar="SRC",
                      help="a source component (its additive value: an SE's E, a waveform's offset) or a "
                           "parameter, component.parameter")
    bode.add_argument("--output", required=True, metavar="VAR",
                      help="a variable by dotted name (J.port.f, c.q) or an expression of the scene's [outputs]")
    bode.add_argument("--from", dest="f_from", nargs="+", default=["0.1", "Hz"], metavar="F",
                      help="lowest frequency (default 0.1 Hz; a number is in Hz)")
    bode.add_argument("--to", dest="f_to", nargs="+", default=["1", "kHz"], metavar="F",
                      help="highest frequency (default 1 kHz)")
    bode.add_argument("--points", type=int, default=200, help="frequencies, log-spaced (default 200)")
    bode.set_defaults(func=cmd_bode)


def _operating(scene: Any, at: str) -> Any:
    """'initial', 'steady' or a time in s (from text such as '0.5 s' or '2')."""
    from ..scenes import SceneError
    from ..scenes.run import literal
    from ..units import UnitError, to_si

    text = at.strip()
    if text in ("initial", "steady"):
        return text
    try:
        t = to_si(literal(text), "s", "--at")
    except UnitError as exc:
        raise SceneError(scene.file, None, f"--at {at!r}: expected 'initial', 'steady' or a time, e.g. '0.5 s' "
                                           f"({exc})") from None
    if not t >= 0:
        raise SceneError(scene.file, None, f"--at {at!r}: a time must not be negative")
    return t


def _frequency(scene: Any, words: list[str], what: str) -> float:
    from ..scenes import SceneError
    from ..units import UnitError, to_si

    text = " ".join(words)
    try:
        value = float(text)
    except ValueError:
        try:
            value = to_si(text, "Hz", what)
        except UnitError as exc:
            raise SceneError(scene.file, None, f"{what} {text!r}: expected a frequency, e.g. '0.1 Hz' or 10 "
                                               f"({exc})") from None
    if not value > 0:
        raise SceneError(scene.file, None, f"{what} {text!r}: a frequency must be positive")
    return value


def _analysis(func):
    """Analysis errors as one line: a bad input/output/option (exit 2) or no operating point (exit 1)."""

    @_guard
    def wrapped(args: argparse.Namespace) -> int:
        from ..analysis import LinearizationError, OperatingPointError

        try:
            return func(args)
        except OperatingPointError as exc:
            _err(f"{args.scene}: {exc}")
            return EXIT_FAILED
        except LinearizationError as exc:
            _err(f"{args.scene}: {exc}")
            return EXIT_BAD_SCENE

    return wrapped


def _describe_point(pt: Any) -> str:
    if pt.how == "steady":
        extra = f"; moving at constant speed: {', '.join(pt.moving)}" if pt.moving else ""
        return f"steady state at t = {pt.t:g} s{extra}" + ("" if pt.unique else " (one of many)")
    if pt.how == "time":
        return f"the state at t = {pt.t:g} s of a run"
    return f"the initial state (t = {pt.t:g} s)"


@_analysis
def cmd_modes(args: argparse.Namespace) -> int:
    from ..analysis import linearize, modes
    from ..analysis.modes import ZERO_HZ
    from ..analysis.shapes import has_planar_points, mode_shape_plot

    scene = _load(args)
    if args.count < 1:
        _err(f"--count must be at least 1, got {args.count}")
        return EXIT_BAD_SCENE
    scene.compile()
    at = _operating(scene, args.at)
    lin = linearize(scene, at=at)
    zero_hz = ZERO_HZ if args.zero_hz is None else args.zero_hz
    m = modes(lin, count=args.count, method=args.method, zero_hz=zero_hz)
    out = Path(args.out) if args.out else Path(f"{_stem(scene.name)}-modes")
    out.mkdir(parents=True, exist_ok=True)
    stem = _stem(scene.name)
    files = [_write_modes_csv(out / f"{stem}_modes.csv", m), _write_shapes_csv(out / f"{stem}_shapes.csv", m)]
    if not args.no_plot and has_planar_points(lin.dae):
        png = mode_shape_plot(m, lin.dae, out / f"{stem}_shapes.png", title=f"{scene.name}: mode shapes")
        if png is not None:
            files.append(png)
    if not args.quiet:
        print(f"scene {scene.name!r} ({scene.file}): {lin.n} unknowns, linearised at {_describe_point(lin.point)}")
        cyc = f" ({m.n_cyclic} of them positions nothing depends on)" if m.n_cyclic else ""
        print(f"{len(m)} modes ({m.method}); {m.n_zero} zero modes below {zero_hz:g} Hz left out{cyc}")
        print(m.table())
    for f in files:
        print(f"wrote {f}")
    return EXIT_OK


@_analysis
def cmd_bode(args: argparse.Namespace) -> int:
    from ..analysis import bode_plot, frequency_response, linearize
    from ..analysis.frequency import log_frequencies

    scene = _load(args)
    scene.compile()
    f_from = _frequency(scene, args.f_from, "--from")
    f_to = _frequency(scene, args.f_to, "--to")
    if not f_to > f_from:
        _err(f"--to ({f_to:g} Hz) must be above --from ({f_from:g} Hz)")
        return EXIT_BAD_SCENE
    if args.points < 2:
        _err(f"--points must be at least 2, got {args.points}")
        return EXIT_BAD_SCENE
    at = _operating(scene, args.at)
    lin = linearize(scene, inputs=[args.input], outputs=[args.output], at=at)
    fr = frequency_response(lin, log_frequencies(f_from, f_to, args.points))
    out = Path(args.out) if args.out else Path(f"{_stem(scene.name)}-bode")
    out.mkdir(parents=True, exist_ok=True)
    stem = _stem(scene.name)
    files = [fr.write_csv(out / f"{stem}_bode.csv")]
    if not args.no_plot:
        png = out / f"{stem}_bode.png"
        try:
            bode_plot(fr, png, title=f"{scene.name}: {fr.outputs[0].name} / {fr.inputs[0].name}")
            files.append(png)
        except ImportError:
            pass  # (no matplotlib: the CSV only)
    if not args.quiet:
        unit = fr.unit()
        print(f"scene {scene.name!r} ({scene.file}): {lin.n} unknowns, linearised at {_describe_point(lin.point)}")
        ch = fr.inputs[0]
        src = f" (source {ch.source})" if ch.source else ""
        print(f"input {ch.name} [{ch.unit or '1'}]{src}; output {fr.outputs[0].name} [{fr.outputs[0].unit or '1'}]; "
              f"|H| in {unit or '1'}")
        print(f"{'f [Hz]':>12}  {'|H|':>12}  {'[dB]':>9}  {'phase [deg]':>11}")
        mag, db, ph = fr.magnitude(), fr.db(), fr.phase_deg()
        import numpy as np

        for i in np.unique(np.linspace(0, len(fr.f) - 1, BODE_ROWS_SHOWN).round().astype(int)):
            print(f"{fr.f[i]:>12.5g}  {mag[i]:>12.5g}  {db[i]:>9.3f}  {ph[i]:>11.3f}")
    for f in files:
        print(f"wrote {f}")
    return EXIT_OK


def _stem(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name) or "scene"


def _write_modes_csv(path: Path, m: Any) -> Path:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["mode", "real [1/s]", "imag [1/s]", "f_n [Hz]", "f_d [Hz]", "zeta"])
        for k, lam in enumerate(m.eigenvalues):
            w.writerow([k + 1, f"{lam.real:.12g}", f"{lam.imag:.12g}", f"{m.frequency_hz[k]:.12g}",
                        f"{m.damped_hz[k]:.12g}", f"{m.damping[k]:.12g}"])
    return path


def _write_shapes_csv(path: Path, m: Any) -> Path:
    import numpy as np

    from ..dae import DIFFERENTIAL

    diff = np.flatnonzero(np.asarray(m.kinds) == DIFFERENTIAL)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variable", "unit"] + [f"mode {k + 1} {part}" for k in range(len(m)) for part in ("real", "imag")])
        for i in diff:
            w.writerow([m.names[i], m.units[i]] + [f"{v:.10g}" for k in range(len(m))
                                                   for v in (m.shapes[k, i].real, m.shapes[k, i].imag)])
    return path
