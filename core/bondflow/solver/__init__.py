"""bondflow's own DAE solver: variable-coefficient BDF (orders 1-5) with
index-2 error control, consistent initialisation, events, dense output and
results that survive failures.

One way in: :func:`solve` (returns :class:`Results`). The stepper
:class:`BDF` and :func:`consistent_init` are public for callers that drive
the integration themselves.
"""

from .bdf import BDF
from .initial import Change, InitError, InitRecord, consistent_init
from .results import EventRecord, Results, solve

__all__ = ["BDF", "Change", "EventRecord", "InitError", "InitRecord", "Results",
           "consistent_init", "solve"]
