"""numpy's functions for one instance's Python floats: what a kernel's float code calls.

A component type's kernel (:mod:`bondflow.compile.kernels`) is Python source written for numpy
arrays of all instances. The same source also runs on the Python floats of one instance (faster
for a few instances), as a generated module whose header reads::

    from bondflow.compile import floatmath as numpy
    from bondflow.compile.floatmath import _pow, _square, scipy

so every ``numpy.f(...)`` of the source calls this module's ``f``, and ``scipy.special.erf`` is
:data:`scipy`'s. The functions are :mod:`math`'s (C's libm) where numpy's have one of the same
meaning, and small Python versions of the others (``heaviside``, ``sign``, ``select``, ...) with
numpy's results at ties and nan.

Results agree with numpy's vectorised calls to roundoff, not to the bit: numpy's SIMD loops
(AVX2, AVX-512) compute exp, log, sin, tanh, pow and others by their own polynomials, each within a
unit or two in the last place (the float64 tolerances of numpy's accuracy tests,
``numpy/_core/tests/test_umath_accuracy.py``), and libm's are as accurate but round otherwise; which
loop runs depends on the machine's CPU.

Where math raises (a domain error: ``sqrt(-1.0)``, ``log(0.0)``; an overflow: ``exp(800.0)``; a
division by zero), numpy gives nan or inf instead, with a warning: the callers catch those errors
and evaluate with numpy (:meth:`bondflow.compile.system.Group.evaluate`,
:data:`bondflow.compile.flat.FLOAT_ERRORS`).
"""

from __future__ import annotations

import math
import operator
from types import SimpleNamespace
from typing import Any

# --- numpy's names, on floats ---------------------------------------------------------------------

sin, cos, tan = math.sin, math.cos, math.tan
arcsin, arccos, arctan, arctan2 = math.asin, math.acos, math.atan, math.atan2
sinh, cosh, tanh = math.sinh, math.cosh, math.tanh
arcsinh, arccosh, arctanh = math.asinh, math.acosh, math.atanh
exp, log, sqrt = math.exp, math.log, math.sqrt
pi, e, nan, inf = math.pi, math.e, math.nan, math.inf
greater, greater_equal, less, less_equal = operator.gt, operator.ge, operator.lt, operator.le
equal, not_equal, logical_not = operator.eq, operator.ne, operator.not_
#: ``numpy.logical_and.reduce((a, b, ...))``, as the printer writes And(a, b, ...)
logical_and = SimpleNamespace(reduce=all)
logical_or = SimpleNamespace(reduce=any)


def empty(shape: tuple[int, int]) -> list[float]:
    """The outputs of one instance: ``shape`` is (outputs, N) with N = 1; a list of shape[0] floats."""
    return [0.0] * shape[0]


def zeros_like(x: float) -> float:
    return 0.0


def heaviside(x: float, h0: float) -> float:
    """numpy.heaviside: 0 below zero, h0 at zero, 1 above, nan at nan."""
    return 1.0 if x > 0 else 0.0 if x < 0 else h0 if x == 0 else x


def sign(x: float) -> float:
    return 1.0 if x > 0 else -1.0 if x < 0 else x  # (0 -> 0, nan -> nan, as numpy's)


def minimum(a: float, b: float) -> float:
    return a if a <= b or a != a else b  # (nan if either is, as numpy's)


def maximum(a: float, b: float) -> float:
    return a if a >= b or a != a else b


def select(conditions: list[Any], choices: list[Any], default: float = math.nan) -> Any:
    """numpy.select on one instance: the choice of the first true condition, else ``default``."""
    return next((v for c, v in zip(conditions, choices) if c), default)


#: the ``numpy.<name>`` that float code may call: a kernel whose source calls another has no float code
NUMPY_NAMES = frozenset({
    "sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh", "tanh", "arcsinh",
    "arccosh", "arctanh", "exp", "log", "sqrt", "pi", "e", "nan", "inf", "greater", "greater_equal", "less",
    "less_equal", "equal", "not_equal", "logical_not", "logical_and", "logical_or", "empty", "zeros_like",
    "heaviside", "sign", "minimum", "maximum", "select"})

# --- the other names float code reads --------------------------------------------------------------

#: ``scipy.special.erf`` and ``erfc``, which the kernel printer writes for sympy's erf, erfc
scipy = SimpleNamespace(special=SimpleNamespace(erf=math.erf, erfc=math.erfc))
#: the ``scipy.special.<name>`` that float code may call
SCIPY_SPECIAL_NAMES = frozenset(vars(scipy.special))


def _square(x: float) -> float:
    """x ** 2 of an expression x (a name is written x * x); C's pow is slower than a product."""
    return x * x


#: x ** c of an array operand, other than the exponents written out (2, -1, 1/2):
#: :mod:`bondflow.compile.kernels`' ``_NumpyPowers``. math.pow is C's pow as ``**`` is, but raises
#: ValueError for a negative base and a fractional exponent where ``**`` returns a complex number.
_pow = math.pow
