"""bondflow's own DAE solver: variable-coefficient BDF (orders 1-5) with index-2 error control,
consistent initialisation, events, stop times, dense output and results that survive failures.

One way in: :func:`solve` (returns :class:`Results`), or :class:`Integrator` for a run driven step by
step. The stepper :class:`BDF` and :func:`consistent_init` are public for callers that drive the
integration themselves. What a DAE must give the solver: :mod:`bondflow.dae`.
"""

from .bdf import BDF
from .initial import Change, InitError, InitRecord, consistent_init
from .integrator import Integrator, solve
from .results import EventRecord, Results
from .threads import single_threaded_blas

__all__ = ["BDF", "Change", "EventRecord", "InitError", "InitRecord", "Integrator", "Results",
           "consistent_init", "single_threaded_blas", "solve"]
