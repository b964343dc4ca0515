"""Linear analysis of any compiled model: linearisation, state space, modes, frequency response.

* :func:`linearize` (model or scene, inputs, outputs, operating point) -> :class:`DescriptorSystem`
  ``E x' = A x + B u, y = C x + D u`` from the compiled exact Jacobians;
  ``.state_space()`` -> :class:`StateSpaceSystem` (numpy A, B, C, D; ``.to_scipy()``, ``.to_control()``).
* :func:`operating_point`, :func:`steady_state`: where to linearise.
* :func:`modes` -> :class:`Modes` (eigenvalues, Hz, damping ratios, shapes by name; dense, or the
  lowest k by shift-invert ``scipy.sparse.linalg.eigs``).
* :func:`frequency_response` -> :class:`FrequencyResponse` (magnitude with units, phase), and
  :func:`bode_plot` (matplotlib, optional).

The command line: ``bondflow modes SCENE`` and ``bondflow bode SCENE --input SRC --output VAR``.
"""

from .frequency import FrequencyResponse, bode_plot, frequency_response
from .linearize import (Channel, DescriptorSystem, LinearizationError, StateSpaceSystem, linearize,
                        parameter_derivative, resolve_input)
from .modes import Modes, modes
from .operating import OperatingPoint, OperatingPointError, operating_point, steady_state

__all__ = ["Channel", "DescriptorSystem", "FrequencyResponse", "LinearizationError", "Modes", "OperatingPoint",
           "OperatingPointError", "StateSpaceSystem", "bode_plot", "frequency_response", "linearize", "modes",
           "operating_point", "parameter_derivative", "resolve_input", "steady_state"]
