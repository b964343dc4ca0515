"""Signals that end a run early: Ctrl-C (SIGINT), SIGTERM (what ``timeout``, a batch scheduler or a Dask nanny
sends) and SIGHUP (a closed terminal) all interrupt a run the same way.

:func:`interrupt_on_signals` (the ``bondflow`` command runs inside it) makes SIGTERM and SIGHUP raise
:class:`Interrupted`, a ``KeyboardInterrupt``, as Python makes SIGINT raise one: the solver then stops,
keeps the results up to then and reports the status "interrupted", the outputs are completed and the
command exits with 128 + the signal's number (130, 143, 129).

:func:`deferred` holds those signals off for the length of a block that must not be cut in half (a block
of rows written to the CSV and the ``.npy``, a file renamed into place, the manifest): a signal that
arrives meanwhile is raised when the block ends.

Only the main thread receives signals in Python; elsewhere both are no-ops. A handler other than Python's
own (or this module's) is left alone: an application that handles a signal keeps doing so.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Any
from collections.abc import Iterator

#: the signals that interrupt a run, where the platform has them
SIGNALS: tuple[int, ...] = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))
NAMES = {getattr(signal, n): n for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)}


class Interrupted(KeyboardInterrupt):
    """A run interrupted by the signal ``signum`` (SIGINT, SIGTERM or SIGHUP)."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(f"interrupted by {describe(signum)}")


#: the signal that raised the last Interrupted (None before any): the solver catches the exception and
#: reports "interrupted"; the scenes layer reads this to say by what
last_signal: int | None = None


def describe(signum: int | None) -> str:
    """``"SIGTERM"``, ``"Ctrl-C (SIGINT)"``; ``"Ctrl-C"`` for an interrupt of unknown origin."""
    if signum is None or signum == getattr(signal, "SIGINT", None):
        return "Ctrl-C (SIGINT)" if signum is not None else "Ctrl-C"
    return NAMES.get(signum, f"signal {signum}")


def exit_code(signum: int | None) -> int:
    """128 + the signal's number, as a shell reports a process ended by it (130 for an unknown interrupt)."""
    return 128 + (signum if signum is not None else int(getattr(signal, "SIGINT", 2)))


def _raise(signum: int, frame: Any) -> None:
    global last_signal
    last_signal = signum
    raise Interrupted(signum)


def _ours(signum: int) -> bool:
    h = signal.getsignal(signum)
    return h is _raise or (signum == getattr(signal, "SIGINT", None) and h is signal.default_int_handler)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def interrupt_on_signals() -> Iterator[None]:
    """Within the block, SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted` (where their handler was
    Python's default: a signal some other code handles, or ignores, is left as it is)."""
    if not _main_thread():
        yield
        return
    saved = {}
    for s in SIGNALS:
        h = signal.getsignal(s)
        if h in (signal.SIG_DFL, signal.default_int_handler):
            saved[s] = h
            signal.signal(s, _raise)
    try:
        yield
    finally:
        for s, h in saved.items():
            signal.signal(s, h)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold off the interrupting signals for the block; one that arrived is raised (as :class:`Interrupted`)
    when it ends. (A SIGINT in the middle of a flush left the CSV 2,000 rows short of the .npz.)"""
    if not _main_thread():
        yield
        return
    caught: list[int] = []
    held = {s: signal.getsignal(s) for s in SIGNALS if _ours(s)}
    for s in held:
        signal.signal(s, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        for s, h in held.items():
            signal.signal(s, h)
        if caught:
            _raise(caught[0], None)


__all__ = ["Interrupted", "interrupt_on_signals", "deferred", "describe", "exit_code", "SIGNALS"]
