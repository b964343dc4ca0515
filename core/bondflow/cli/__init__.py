"""The ``bondflow`` command. Each subcommand lives in a module of this package that
defines ``add_parser(subparsers)``; the parser's ``func(args) -> int`` runs it.

Building the parser imports the subcommand modules only, which import nothing heavy at their top (numpy,
sympy, pint and the plugins are imported by the command that needs them), so ``bondflow --version`` and
``bondflow plugins --names`` start about as fast as Python does."""

from __future__ import annotations

import argparse
import importlib
import sys

SUBCOMMANDS = ("scene_commands", "sweep_commands", "plugin_commands", "analysis_commands", "scaffold_commands")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bondflow", description="Bond-graph modelling and simulation")
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command")
    for name in SUBCOMMANDS:
        try:
            module = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            continue
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.version:
        from .. import __version__

        print(f"bondflow {__version__}")
        return 0
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # (the reader went away: `bondflow plugins | head`)
        import os

        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return 141


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
