"""Published DAE test problems with reference solutions, on the DAE protocol
of :mod:`bondflow.dae` (numpy and scipy only).

=================  =====  =====  ============================  =====================
problem            n      index  reference                     ode_form()
=================  =====  =====  ============================  =====================
Robertson          3      1      t = 4e10, all 3               reduced ODE (y1, y2)
Pendulum           5      2      t = 10, x and lambda          angle ODE
Transistor         8      1      t = 0.2, all 8                underlying ODE
SliderCrank        24     2      t = 0.1, the 7 positions      acceleration level
CarAxis            12/10  2      t = 3, the test set's 10      acceleration level
RCLadder(N)        N      0      t = 10, N = 10 and 1000 only  itself
=================  =====  =====  ============================  =====================

Every problem: ``residual``, ``jacobians`` (analytic dF/dy, dF/dy', CSC with
a fixed pattern), ``jacobian(t, y, yp, c)`` (fixed pattern, see
:meth:`ReferenceProblem.jacobian`), ``kinds``/``eq_kinds``, consistent
``y0``/``yp0`` (each module says how they were obtained), ``reference``
(:class:`Reference`: ``t_end``, ``y``, ``indices``; score with
``scd(ref.select(y), ref.y)``), and ``casadi_residual`` (the residual in
generic arithmetic, for the CasADi benchmarks). :mod:`.checks` holds the
finite-difference Jacobian checks; :mod:`.scores` the test-set scores.
"""
from ._base import ODEForm, Reference, ReferenceProblem
from .car_axis import CarAxis
from .pendulum import Pendulum
from .rc_ladder import RCLadder
from .robertson import Robertson
from .slider_crank import SliderCrank
from .transistor import Transistor
from .scores import mescd, scd

__all__ = ["CarAxis", "ODEForm", "Reference", "Pendulum", "RCLadder", "ReferenceProblem", "Robertson", "SliderCrank",
           "Transistor", "mescd", "scd"]
