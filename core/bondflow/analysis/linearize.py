"""Linearisation of a compiled DAE at an operating point, and its reduction to a state space.

At an operating point (t, y*, y'*) (:mod:`.operating`) the model
F(t, y, y', u) = 0 with inputs u becomes, for small changes,

    dF/dy dy + dF/dy' dy' + dF/du du = 0,

the descriptor system ``E x' = A x + B u, y_out = C x + D u`` with x = dy
(every unknown of the full compiled model), E = dF/dy', A = -dF/dy and
B = -dF/du (:class:`DescriptorSystem`). dF/dy and dF/dy' are the compiled
kernels' exact partial derivatives (:meth:`CompiledDAE.jacobians`), never
difference quotients of the residual.

Inputs are parameters (``"motor.R"``) or sources (``"supply"``: the source's
one parameter that enters its law additively, e.g. an SE's E, a sine source's
offset). dF/dp is exact too: the component type's residuals are sympy
expressions (:func:`kernel_expressions`), differentiated with respect to the
parameter and evaluated at the instance's values, so only that component's
rows are touched and no step size is chosen.

Outputs are variables by any of their names (C is a signed unit row) or a
scene's output expressions (C is the expression's exact gradient, from sympy).

The reduction to a state space (:meth:`DescriptorSystem.state_space`) uses the
structure the compiler found (:mod:`bondflow.compile.structure`): variable
kinds (differential, algebraic, index-2) and the constraint equations of
index two. With S the differential variables and the algebraic variables of
the constraints, O the other algebraic and the index-2 variables, N the
equations that are not constraints and Q the constraints (which hold only S):

1. the constraints are differentiated once (Q: dF/dy_S x_S' + dF_Q/du u' = 0),
   which leaves a system of index one in the unknowns (x_S', x_O); its matrix

       K = [[dF_N/dy'_S, dF_N/dy_O], [dF_Q/dy_S, 0]]

   is nonsingular exactly when the structural index-2 analysis holds
   numerically (the compiler's matching says it is structurally), so one LU
   of K gives x_S' = F x_S + G u + H u' and x_O = F_O x_S + G_O u + H_O u';
2. the constraints themselves, dF_Q/dy_S x_S + dF_Q/du u = 0, are solved for
   as many variables of S as there are constraints (the algebraic ones of the
   constraints first, then differential ones chosen by QR with column pivoting:
   generalized coordinate partitioning, Wehage & Haug, J. Mech. Design 104,
   1982); the rest of S are the states, each one a named variable of the model.

This is the descriptor reduction of Kunkel & Mehrmann (*Differential-Algebraic
Equations*, EMS 2006, ch. 3-4: the strangeness-free form from the derivative
array, here with the compiler's index-2 structure in place of rank decisions),
and the states that are left span the finite eigenvalues of the pencil
(Dai, *Singular Control Systems*, Springer 1989, ch. 1-2; Kailath, *Linear
Systems*, 1980, on the proper part). Without constraints (index one) step 2
is empty and the states are the differential variables. An input that enters a
constraint (a prescribed velocity) makes x_S' depend on u'; the states are then
shifted by H u (x - H u, the usual realisation of a proper transfer function),
and an output that still depends on u' (a force on a body whose velocity is
prescribed) has an improper transfer function: :meth:`DescriptorSystem.state_space`
says so, while :meth:`DescriptorSystem.frequency_response` works from the
descriptor form and needs no reduction.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any
from collections.abc import Sequence

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import sympy

from ..components import did_you_mean
from ..dae import ALGEBRAIC, CONSTRAINT, DIFFERENTIAL, INDEX2
from ..units import simplify_unit
from .operating import OperatingPoint, full_model, operating_point

if TYPE_CHECKING:
    from .frequency import FrequencyResponse

#: up to this many unknowns the reduction factors K densely (LAPACK), above by sparse LU (SuperLU)
DENSE_REDUCE_MAX = 2000
#: up to this many unknowns a frequency response solves (s E - A) X = B densely, above by sparse LU (one
#: factorisation per frequency either way)
DENSE_TRANSFER_MAX = 200
#: a state space with more states than this is not formed (its A is dense: at 10,000 states 800 MB);
#: the sparse paths (modes by shift-invert, frequency responses from the descriptor form) need none
STATE_SPACE_MAX = 6000
#: a pivot of the constraints' QR below this fraction of the largest one: the constraints are dependent
CONSTRAINT_RANK_TOL = 1e-10
#: a u' coefficient below this fraction of the output's other coefficients counts as zero
IMPROPER_TOL = 1e-9


class LinearizationError(ValueError):
    """An input, output or operating point that cannot be used, or a system that cannot be reduced."""


@dataclass(frozen=True)
class Channel:
    """An input or output: ``name``, SI ``unit``, ``kind`` ("parameter", "variable" or "expression") and,
    for an input given as a source, ``source`` (the component path it was resolved from)."""

    name: str
    unit: str
    kind: str
    source: str = ""


# ----- exact derivatives with respect to parameters ---------------------------------------------------
def _symbol_names(kernel: Any) -> tuple[list[str], list[str]]:
    """Names of the kernel's sympy symbols for its local unknowns and its states' derivatives, in kernel
    order (:class:`bondflow.components.Symbols`: a power port's ``<port>_e<k>``/``<port>_f<k>``)."""
    local = []
    for lv in kernel.local:
        if lv.kind in ("effort", "flow"):
            local.append(f"{lv.port}_{'e' if lv.kind == 'effort' else 'f'}{lv.index}")
        else:
            local.append(lv.name)
    ders = [f"der_{kernel.local[i].name}" for i in kernel.state_local]
    return local, ders




def kernel_expressions(kernel: Any) -> tuple[sympy.Expr, ...]:
    """The residuals of a component type as sympy expressions in symbols named as :func:`_symbol_names`,
    its parameters, modes and t (the kernel's own, also when it was read from the disk cache or
    unpickled)."""
    return tuple(kernel.symbolic)


def _instance_values(dae: Any, g: Any, j: int, t: float, y: np.ndarray, yp: np.ndarray) -> dict[str, float]:
    """Every symbol of instance j of group g by name: local unknowns, derivatives, parameters, modes, t."""
    local, ders = _symbol_names(g.kernel)
    vals = dict(zip(local, (g.S[:, j] * y[g.L[:, j]]).tolist()))
    if len(ders):
        vals.update(zip(ders, (g.Sd[:, j] * yp[g.Ld[:, j]]).tolist()))
    vals.update(zip(g.kernel.params, g.P[:, j].tolist()))
    vals.update(zip(g.kernel.modes, g.M[:, j].tolist()))
    vals["t"] = float(t)
    return vals


def _evaluate(expr: sympy.Expr, vals: dict[str, float]) -> float:
    expr = sympy.sympify(expr)
    sub = {s: sympy.Float(vals[s.name]) for s in expr.free_symbols if s.name in vals}
    out = complex(expr.xreplace(sub).evalf())
    if abs(out.imag) > 1e-12 * max(abs(out.real), 1.0):
        raise LinearizationError(f"the derivative {expr} is complex at the operating point ({out})")
    return out.real


def _param_location(full: Any, path: str) -> tuple[Any, int, int]:
    try:
        return full._param_slot(path)
    except KeyError as exc:
        raise LinearizationError(f"input {path!r}: {exc.args[0]}") from None


def parameter_derivative(full: Any, path: str, t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
    """dF/dp (n,) of the full compiled model at (t, y, yp) for the parameter at ``path`` (``"motor.R"``).

    Exact: the component type's residuals (sympy) differentiated with respect to the parameter and
    evaluated at the instance's values; only that instance's rows are nonzero."""
    g, i, j = _param_location(full, path)
    k = g.kernel
    pname = k.params[i]
    vals = _instance_values(full, g, j, t, y, yp)
    out = np.zeros(full.n)
    for eq, expr in enumerate(kernel_expressions(k)):
        sym = next((s for s in expr.free_symbols if s.name == pname), None)
        if sym is None:
            continue
        d = sympy.diff(expr, sym)
        if d != 0:
            out[g.row0 + eq * g.N + j] = _evaluate(d, vals)
    return out


def _parameter_unit(full: Any, path: str) -> str:
    from ..units import fill_placeholders

    g, i, j = _param_location(full, path)
    comp = full.leaves[g.leaves[j]]
    decl = next((p for p in comp.active_parameters() if p.name == g.kernel.params[i]), None)
    if decl is None:
        return ""
    unit = fill_placeholders(decl.unit, {name: (ds[j].effort_units[0], ds[j].flow_units[0])
                                         for name, ds in g.port_domains.items()})
    return simplify_unit(unit) if unit else ""


def _additive_parameters(full: Any, comp_path: str) -> tuple[list[str], list[str]] | None:
    """(parameters that enter some equation of the component with a constant coefficient, all its
    parameters), or None when there is no component at ``comp_path`` with parameters."""
    for g in full.groups:
        for leaf in g.leaves:
            if full.paths[leaf] != comp_path:
                continue
            k = g.kernel
            found = []
            for pname in k.params:
                for expr in kernel_expressions(k):
                    sym = next((s for s in expr.free_symbols if s.name == pname), None)
                    if sym is None:
                        continue
                    d = sympy.diff(expr, sym)
                    if d != 0 and not d.free_symbols:
                        found.append(pname)
                        break
            return found, list(k.params)
    return None


def resolve_input(full: Any, name: str) -> Channel:
    """The input ``name``: a parameter path (``"motor.R"``), or a source component (``"supply"``), whose
    input is its one parameter that enters its law additively (an SE's E, an SF's F, a waveform's
    offset). Raises :class:`LinearizationError` naming what exists."""
    comp = _additive_parameters(full, name)
    if comp is not None:
        additive, every = comp
        if len(additive) == 1:
            pname = f"{name}.{additive[0]}"
            return Channel(pname, _parameter_unit(full, pname), "parameter", source=name)
        detail = ("it has no parameter that enters its equations additively" if not additive else
                  f"several of its parameters enter its equations additively ({', '.join(additive)})")
        raise LinearizationError(
            f"input {name!r}: {detail}, so it is not a source with one value to perturb; give a parameter as "
            f"the input, {' or '.join(repr(f'{name}.{p}') for p in every[:4]) or 'none'}"
            f"{' ...' if len(every) > 4 else ''} (the input is then a change of that parameter)")
    try:
        full._param_slot(name)
    except KeyError as exc:
        comps = sorted({full.paths[leaf] for g in full.groups for leaf in g.leaves if g.kernel.params})
        raise LinearizationError(
            f"input {name!r}: no source component or parameter of that name ({exc.args[0]}); an input is a source "
            f"(a component path such as {comps[0] if comps else 'src'!r}) or a parameter (component.parameter)"
            f"{did_you_mean(name, comps)}") from None
    return Channel(name, _parameter_unit(full, name), "parameter")


def _input_columns(full: Any, inputs: Sequence[Channel], pt: OperatingPoint) -> np.ndarray:
    cols = [parameter_derivative(full, ch.name, pt.t, pt.y, pt.yp) for ch in inputs]
    return np.column_stack(cols) if cols else np.zeros((full.n, 0))


def _output_row(full: Any, name: str, plan: Any, pt: OperatingPoint) -> tuple[Channel, np.ndarray]:
    """(channel, C row (n,)) of an output: a variable by any name, or an expression of the scene's plan."""
    row = np.zeros(full.n)
    if plan is not None:
        col = next((c for c in plan.columns if c.name == name and c.index < 0), None)
        if col is not None:
            expr, args = col.symbolic
            signs = col.func[1]
            idx = plan.needed[list(col.args)]
            vals = {args[0].name: pt.t}
            vals.update({a.name: float(s * pt.y[i]) for a, s, i in zip(args[1:], signs, idx)})
            for a, s, i in zip(args[1:], signs, idx):
                d = sympy.diff(expr, a)
                if d != 0:
                    row[i] += s * _evaluate(d, vals)
            return Channel(name, col.unit, "expression"), row
    try:
        i, sign = full.lookup(name)
    except KeyError:
        extra = [c.name for c in plan.columns if c.index < 0] if plan is not None else []
        states = [full.names[k] for k in np.flatnonzero(np.asarray(full.kinds) == DIFFERENTIAL)][:6]
        raise LinearizationError(
            f"output {name!r}: no variable{' or scene expression' if plan is not None else ''} of that name"
            f"{did_you_mean(name, list(full.alias) + extra)}; an output is a variable by a dotted name (r.port.f, "
            f"c.q; states here: {', '.join(states) or 'none'})"
            f"{' or an expression of [outputs]' if plan is not None else ''}"
            f"{(': ' + ', '.join(extra)) if extra else ''}") from None
    row[i] = sign
    return Channel(name, full.units[i], "variable"), row


# ----- the descriptor system --------------------------------------------------------------------------
@dataclass
class DescriptorSystem:
    """The linearisation ``E x' = A x + B u, y = C x + D u`` of a compiled model at an operating point.

    Shapes: E, A (n, n) scipy.sparse CSC (n: unknowns of the full compiled model); B (n, m); C (p, n);
    D (p, m), numpy arrays. x are the changes of the model's unknowns (``states``, with ``state_units``:
    SI, as the model's), u of the inputs (``inputs``: :class:`Channel`), y of the outputs. E = dF/dy',
    A = -dF/dy, B = -dF/du at ``point``; ``kinds`` / ``eq_kinds`` are the compiler's classes of the
    unknowns and equations, ``dae`` the full compiled model.
    """

    E: sp.csc_matrix
    A: sp.csc_matrix
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: list[str]
    state_units: list[str]
    inputs: list[Channel]
    outputs: list[Channel]
    kinds: np.ndarray
    eq_kinds: np.ndarray
    point: OperatingPoint
    dae: Any = field(repr=False, default=None)
    _reduced: Any = field(repr=False, default=None)

    @property
    def n(self) -> int:
        return self.E.shape[0]

    def transfer(self, s: complex) -> np.ndarray:
        """H(s) = C (s E - A)^{-1} B + D, complex (p, m), at one point s [1/s] of the complex plane."""
        return _transfer(self, np.array([s]))[0]

    def frequency_response(self, f_hz: Sequence[float] | np.ndarray) -> FrequencyResponse:
        """H(j 2 pi f) at the frequencies f [Hz]: a :class:`bondflow.analysis.frequency.FrequencyResponse`."""
        from .frequency import frequency_response

        return frequency_response(self, f_hz)

    def state_space(self) -> StateSpaceSystem:
        """The minimal state space (A, B, C, D) of the finite dynamics (see the module docstring).

        Raises :class:`LinearizationError` for a singular K (the operating point is a singular
        configuration), dependent constraints, an improper transfer function (an output depending on
        an input's derivative), or more than :data:`STATE_SPACE_MAX` states."""
        if self._reduced is None:
            self._reduced = _reduce(self)
        return self._reduced

    def __repr__(self) -> str:
        return (f"DescriptorSystem(n={self.n}, inputs={[c.name for c in self.inputs]}, "
                f"outputs={[c.name for c in self.outputs]}, at {self.point.how} t={self.point.t:g} s)")


@dataclass
class StateSpaceSystem:
    """A state space x' = A x + B u, y = C x + D u reduced from a :class:`DescriptorSystem`.

    Shapes: A (k, k), B (k, m), C (p, k), D (p, m), numpy arrays in SI units. ``states`` (k,) are
    variables of the model by name (the differential variables left after the constraints are solved
    for the others), with ``state_units``; ``inputs``, ``outputs`` as the descriptor's. Every unknown of
    the model follows from the states and inputs: dy = ``full_x`` x + ``full_u`` u (+ ``full_du`` u'),
    (n, k), (n, m), (n, m) (``full_du`` nonzero only where an input enters a constraint; the states are
    then x = dy_states - ``shift`` u). ``cyclic``: positions of the states that no equation depends on
    (their columns of A are zero: integrators such as a motor angle).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: list[str]
    state_units: list[str]
    inputs: list[Channel]
    outputs: list[Channel]
    full_x: np.ndarray
    full_u: np.ndarray
    full_du: np.ndarray
    shift: np.ndarray
    cyclic: np.ndarray
    descriptor: DescriptorSystem = field(repr=False, default=None)

    @property
    def input_names(self) -> list[str]:
        return [c.name for c in self.inputs]

    @property
    def output_names(self) -> list[str]:
        return [c.name for c in self.outputs]

    def to_scipy(self) -> Any:
        """A :class:`scipy.signal.StateSpace` (continuous time) with the same matrices."""
        import scipy.signal

        return scipy.signal.StateSpace(self.A, self.B, self.C, self.D)

    def to_control(self) -> Any:
        """A python-control ``StateSpace`` with the states', inputs' and outputs' names (needs the optional
        package ``control``: ``pip install bondflow[control]``)."""
        try:
            import control
        except ImportError:
            raise ImportError("to_control() needs python-control: pip install control (or bondflow[control])") \
                from None
        return control.ss(self.A, self.B, self.C, self.D, states=[_ident(s) for s in self.states],
                          inputs=[_ident(c.name) for c in self.inputs],
                          outputs=[_ident(c.name) for c in self.outputs])

    def eigenvalues(self) -> np.ndarray:
        """The eigenvalues of A [1/s], complex (k,)."""
        return np.linalg.eigvals(self.A) if len(self.A) else np.zeros(0, dtype=complex)

    def frequency_response(self, f_hz: Sequence[float] | np.ndarray) -> FrequencyResponse:
        """H(j 2 pi f) = C (j 2 pi f I - A)^{-1} B + D at f [Hz] (see :mod:`.frequency`)."""
        from .frequency import frequency_response

        return frequency_response(self, f_hz)

    def __repr__(self) -> str:
        return (f"StateSpaceSystem({len(self.states)} states, inputs={self.input_names}, "
                f"outputs={self.output_names})")


def _ident(name: str) -> str:
    # python-control refuses '.' in signal names ("'.' not allowed", 0.10): c.port.e becomes c_port_e
    return name.replace(".", "_")


def linearize(model: Any, inputs: Sequence[str] = (), outputs: Sequence[str] = (), at: Any = "initial", *,
              scene: Any = None, **point_options: Any) -> DescriptorSystem:
    """Linearise a compiled model (or a :class:`bondflow.scenes.Scene`) at an operating point.

    ``model``: a compiled DAE (:class:`~bondflow.compile.CompiledDAE`, or a reduced one: its full model
    is used) or a Scene (compiled if needed; then outputs may also be the scene's output expressions).
    ``inputs``: names of sources or parameters; ``outputs``: names of variables (any alias) or scene
    expressions (whose parameters are constants: a parameter input does not enter their D); ``at``:
    "initial" (default), "steady", a time [s] of a run, or an
    :class:`~bondflow.analysis.operating.OperatingPoint`; ``point_options`` go to
    :func:`~bondflow.analysis.operating.operating_point` (for a scene, the scene's rtol and atol are
    used for a run unless given). Returns a :class:`DescriptorSystem`.
    """
    plan = None
    if hasattr(model, "spec") and hasattr(model, "compile"):  # a Scene
        scene = model
        if scene.dae is None:
            scene.compile()
        model = scene.dae
        if not isinstance(at, (str, OperatingPoint)):
            settings = scene.settings(float(at)) if scene.spec.simulation is not None else {}
            for key in ("rtol", "atol", "max_step", "index2", "max_order"):
                if key in settings and key not in point_options:
                    point_options[key] = settings[key]
    full = full_model(model)
    if scene is not None and scene.dae is model:
        from ..scenes.outputs import OutputPlan, check_plot_panels

        # (in the full model's unknowns, which the linearisation is made in, also where the scene's model
        # is a reduced one)
        plan = OutputPlan(full, scene.spec)
        check_plot_panels(plan, scene.spec)
    if isinstance(inputs, str):
        inputs = [inputs]
    if isinstance(outputs, str):
        outputs = [outputs]
    ins = [resolve_input(full, name) for name in inputs]
    pt = operating_point(model, at, **point_options)
    jy, jyp = full.jacobians(pt.t, pt.y, pt.yp)
    jy, jyp = sp.csc_matrix(jy), sp.csc_matrix(jyp)
    Bu = -_input_columns(full, ins, pt)
    outs, rows = [], []
    for name in outputs:
        ch, row = _output_row(full, name, plan, pt)
        outs.append(ch)
        rows.append(row)
    C = np.vstack(rows) if rows else np.zeros((0, full.n))
    D = np.zeros((len(outs), len(ins)))
    names = list(full.names)
    units = list(full.units)
    return DescriptorSystem(E=jyp, A=-jy, B=Bu, C=C, D=D, states=names, state_units=units, inputs=ins,
                            outputs=outs, kinds=np.asarray(full.kinds).copy(),
                            eq_kinds=np.asarray(full.eq_kinds).copy(),
                            point=pt, dae=full)


# ----- the reduction ----------------------------------------------------------------------------------
class _Solver:
    """Solves K X = R for dense right-hand sides: LAPACK's LU up to DENSE_REDUCE_MAX unknowns, SuperLU above."""

    def __init__(self, K: sp.csc_matrix, what: str):
        n = K.shape[0]
        self.dense = n <= DENSE_REDUCE_MAX
        if self.dense:
            Kd = K.toarray()
            with warnings.catch_warnings():  # (singular: reported below, with what it means)
                warnings.simplefilter("ignore", sla.LinAlgWarning)
                self.lu = sla.lu_factor(Kd)
            diag = np.abs(np.diag(self.lu[0]))
            singular = not (diag.min(initial=np.inf) > 1e-13 * max(diag.max(initial=0.0), 1e-300)) if n else False
        else:
            try:
                self.lu = spla.splu(K.tocsc())
                singular = False
            except RuntimeError:
                singular = True
        if singular:
            raise LinearizationError(what)

    def solve(self, R: np.ndarray) -> np.ndarray:
        if R.shape[1] == 0:
            return np.zeros((R.shape[0], 0))
        return sla.lu_solve(self.lu, R) if self.dense else self.lu.solve(np.asarray(R, dtype=float))


def _reduce(ds: DescriptorSystem) -> StateSpaceSystem:
    n = ds.n
    names = ds.states
    kinds = np.asarray(ds.kinds)
    eqk = np.asarray(ds.eq_kinds)
    Jy = sp.csc_matrix(-ds.A)
    Jyp = sp.csc_matrix(ds.E)
    Ju = -np.asarray(ds.B)
    m = Ju.shape[1]
    is_con = eqk == CONSTRAINT
    # the algebraic variables of the constraints (the over-determined block of the structure analysis)
    Jcon = sp.csr_matrix(Jy)[np.flatnonzero(is_con)]
    in_con = np.zeros(n, dtype=bool)
    in_con[Jcon.indices] = True
    if (in_con & (kinds == INDEX2)).any():
        bad = [names[i] for i in np.flatnonzero(in_con & (kinds == INDEX2))[:4]]
        raise LinearizationError(f"cannot reduce: the index-2 variables {', '.join(bad)} appear in constraint "
                                 f"equations (not a structure the reduction knows)")
    S = np.flatnonzero((kinds == DIFFERENTIAL) | ((kinds == ALGEBRAIC) & in_con))
    O = np.setdiff1d(np.arange(n), S)
    Q = np.flatnonzero(is_con)
    n_diff = int((kinds == DIFFERENTIAL).sum())
    k_states = n_diff - (len(Q) - (len(S) - n_diff))
    if k_states > STATE_SPACE_MAX:
        raise LinearizationError(
            f"a state space of {k_states} states is not formed (its A would be dense: "
            f"{k_states ** 2 * 8 / 1e9:.1f} GB); "
            f"modes(..., count=k) and frequency responses work on the sparse descriptor form without it")
    maskN = sp.diags((~is_con).astype(float))
    maskQ = sp.diags(is_con.astype(float))
    K = sp.hstack([maskN @ Jyp[:, S] + maskQ @ Jy[:, S], maskN @ Jy[:, O]], format="csc")
    solver = _Solver(K, "cannot reduce: with the constraints differentiated once, the equations do not fix the "
                        "derivatives and the algebraic unknowns at this operating point (K is singular): a "
                        "mechanism at a dead point or a singular configuration?")
    rhs_x = -(maskN @ Jy[:, S]).toarray()
    rhs_u = -(maskN @ sp.csc_matrix(Ju)).toarray() if m else np.zeros((n, 0))
    rhs_du = -(maskQ @ sp.csc_matrix(Ju)).toarray() if m else np.zeros((n, 0))
    W = solver.solve(np.hstack([rhs_x, rhs_u, rhs_du]))
    ns = len(S)
    F, G, H = W[:, :ns], W[:, ns:ns + m], W[:, ns + m:]
    F_S, G_S, H_S = F[:ns], G[:ns], H[:ns]
    F_O, G_O, H_O = F[ns:], G[ns:], H[ns:]

    # coordinate partitioning of the constraints dF_Q/dy_S x_S + dF_Q/du u = 0
    A_Q = Jy[Q][:, S].toarray() if len(Q) else np.zeros((0, ns))
    B_Q = Ju[Q] if len(Q) else np.zeros((0, m))
    dep = _dependent_columns(A_Q, kinds[S] == ALGEBRAIC, [names[i] for i in S])
    ind = np.setdiff1d(np.arange(ns), dep)
    T = np.zeros((ns, len(ind)))
    P = np.zeros((ns, m))
    T[ind, np.arange(len(ind))] = 1.0
    if len(dep):
        lu = sla.lu_factor(A_Q[:, dep])
        T[dep] = -sla.lu_solve(lu, A_Q[:, ind])
        if m:
            P[dep] = -sla.lu_solve(lu, B_Q)
    # x_I' = F_I (T x_I + P u) + G_I u + H_I u'
    A_r = F_S[ind] @ T
    B_w = F_S[ind] @ P + G_S[ind]
    H_I = H_S[ind]
    B_r = A_r @ H_I + B_w  # the states shifted by H_I u (zero unless an input enters a constraint)
    # every unknown from the (shifted) states and the inputs
    X_x = np.zeros((n, len(ind)))
    X_u = np.zeros((n, m))
    X_du = np.zeros((n, m))
    X_x[S] = T
    X_u[S] = T @ H_I + P
    X_x[O] = F_O @ T
    X_u[O] = F_O @ (T @ H_I + P) + G_O
    X_du[O] = H_O
    C = np.asarray(ds.C)
    C_r = _chop(C @ X_x, np.abs(C) @ np.abs(X_x))
    D_r = _chop(np.asarray(ds.D) + C @ X_u, np.abs(ds.D) + np.abs(C) @ np.abs(X_u))
    A_r = _chop(A_r, np.abs(F_S[ind]) @ np.abs(T))
    B_r = _chop(B_r, np.abs(A_r) @ np.abs(H_I) + np.abs(F_S[ind]) @ np.abs(P) + np.abs(G_S[ind]))
    improper = C @ X_du
    for a in range(improper.shape[0]):
        for b in range(m):
            size = np.abs(C[a]) @ (np.abs(X_u[:, b]) + np.abs(X_x) @ np.ones(X_x.shape[1]))
            if abs(improper[a, b]) > IMPROPER_TOL * max(size, 1e-300) and abs(improper[a, b]) > 1e-300:
                raise LinearizationError(
                    f"output {ds.outputs[a].name!r} depends on the derivative of input {ds.inputs[b].name!r} "
                    f"(coefficient {improper[a, b]:.3g}): its transfer function is improper and has no state space "
                    f"(e.g. a force on a body whose velocity the input prescribes); its frequency response from the "
                    f"descriptor form is available (frequency_response)")
    states = [names[S[i]] for i in ind]
    units = [ds.state_units[S[i]] for i in ind]
    # (a position nothing depends on has a zero column of dF/dy, so of K^{-1} dF/dy and of A_r: exactly)
    cyc = np.flatnonzero(~np.any(A_r != 0.0, axis=0)) if len(ind) else np.zeros(0, dtype=np.int64)
    return StateSpaceSystem(A=A_r, B=B_r, C=C_r, D=D_r, states=states, state_units=units, inputs=list(ds.inputs),
                            outputs=list(ds.outputs), full_x=X_x, full_u=X_u, full_du=X_du, shift=H_I, cyclic=cyc,
                            descriptor=ds)


def _chop(M: np.ndarray, size: np.ndarray, rel: float = 1e-14) -> np.ndarray:
    """M with the entries that are roundoff of their own sum set to zero (below rel times ``size``, the
    sum of the magnitudes of their terms): a D of 1e-31 where the terms cancel makes scipy's conversion
    to a transfer function warn of bad coefficients."""
    out = np.array(M, dtype=float)
    out[np.abs(out) <= rel * size] = 0.0
    return out


def _dependent_columns(A_Q: np.ndarray, algebraic: np.ndarray, names: list[str]) -> np.ndarray:
    """Columns of the constraint matrix A_Q (q, s) to solve the constraints for: every algebraic column,
    then q - (their number) differential ones by QR with column pivoting of the rest projected on the
    complement of the algebraic columns' range (generalized coordinate partitioning)."""
    q = A_Q.shape[0]
    if q == 0:
        return np.zeros(0, dtype=np.int64)
    alg = np.flatnonzero(algebraic)
    diff = np.flatnonzero(~algebraic)
    scale = max(np.abs(A_Q).max(), 1e-300)
    if len(alg) > q:
        raise LinearizationError(f"cannot reduce: {len(alg)} algebraic variables in {q} constraint equations")
    R = A_Q[:, diff]
    if len(alg):
        Qa, Ra, _ = sla.qr(A_Q[:, alg], mode="economic", pivoting=True)
        d = np.abs(np.diag(Ra))
        if len(d) and d.min() <= CONSTRAINT_RANK_TOL * scale:
            raise LinearizationError("cannot reduce: the algebraic variables of the constraints are not fixed by "
                                     "them at this operating point (a dependent constraint)")
        R = R - Qa @ (Qa.T @ R)
    r = q - len(alg)
    if r == 0:
        return alg
    _, Rr, piv = sla.qr(R, mode="economic", pivoting=True)
    d = np.abs(np.diag(Rr))
    if len(d) < r or d[r - 1] <= CONSTRAINT_RANK_TOL * scale:
        raise LinearizationError(
            f"cannot reduce: the {q} constraint equations are dependent at this operating point (rank "
            f"{len(alg) + int(np.sum(d > CONSTRAINT_RANK_TOL * scale))} < {q}): redundant joints or a singular "
            f"configuration of the mechanism")
    return np.sort(np.concatenate([alg, diff[piv[:r]]]))


def _transfer(sys: Any, s: np.ndarray) -> np.ndarray:
    """H at each point s (k,) [1/s]: complex (k, p, m); from the descriptor form (sparse LU of s E - A
    above DENSE_TRANSFER_MAX unknowns) or from a state space."""
    s = np.asarray(s, dtype=complex).ravel()
    B, C, D = np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D)
    p, m = D.shape
    out = np.empty((len(s), p, m), dtype=complex)
    if isinstance(sys, StateSpaceSystem):
        k = sys.A.shape[0]
        if k == 0:
            out[:] = D
            return out
        # a Hessenberg form once (Laub, IEEE TAC 26, 1981: it keeps the solves well conditioned and lets
        # them be structured), then one solve per point
        Hh, Z = sla.hessenberg(sys.A, calc_q=True)
        Bz, Cz = Z.T @ B, C @ Z
        I = np.eye(k)
        for i, si in enumerate(s):
            out[i] = Cz @ np.linalg.solve(si * I - Hh, Bz) + D
        return out
    E, A = sp.csc_matrix(sys.E), sp.csc_matrix(sys.A)
    n = E.shape[0]
    dense = n <= DENSE_TRANSFER_MAX
    Ed, Ad = (E.toarray(), A.toarray()) if dense else (None, None)
    for i, si in enumerate(s):
        if dense:
            X = np.linalg.solve(si * Ed - Ad, B.astype(complex))
        else:
            X = spla.splu((si * E - A).tocsc()).solve(B.astype(complex))
        out[i] = C @ X + D
    return out
