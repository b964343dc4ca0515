"""The cyclic garbage collector, paused while bondflow makes many small objects that live on."""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def collector_paused() -> Iterator[None]:
    """Pause the cyclic garbage collector inside the block and restore its state after.

    Reading a large scene, building its model and compiling a model make a few small containers per
    component that live on: the collector's passes over the growing heap find nothing to free, and took
    60 % of a 10,000-cell flat scene's shape check and a fifth of a 10,000-stage RC ladder's compile.
    Reference counting still frees what is dropped meanwhile."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()
