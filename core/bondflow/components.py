"""The component protocol.

A component type is a short class that declares its ports, parameters (each
with an SI unit and a default), states (differential variables), internal
algebraic variables, discrete modes and optional effects, and writes its
constitutive relations as sympy residuals in :meth:`Component.equations`.
Nothing assigns causality. The relations are derived once per component
*type* (class, active effects, port sizes and structural options) and turned
into one vectorised kernel evaluated over all instances of that type.

Example, a linear capacitor on a generic port::

    class C(Component):
        ports = (Power("p"),)
        parameters = (Param("C", "{p.f}*s/{p.e}", 1.0),)
        states = (State("q", "{p.f}*s", 0.0),)

        def equations(self, s):
            return [s.der(s.q) - s.p.f, s.p.e - s.q / s.C]

Variables of a power port follow the power-in convention (e * f is the power
into the component).

sympy is imported only where the equations are built (:class:`Symbols`), so that declaring and
instantiating components, and running a model whose kernels are cached, does not pay for it.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass
from typing import Any, ClassVar
from collections.abc import Iterable, Mapping, Sequence

from typing import TYPE_CHECKING

from .ports import Power, PortRef, PortSpec, Signal, get_domain
from .units import UnitError, simplify_unit, to_si

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np
    import sympy


class ModelError(ValueError):
    """A model that cannot be built: names what is wrong, where, and what was expected."""


_BOUND_ONE_SIDED = re.compile(r"^\s*(>=|<=|>|<)\s*(\S+)\s*$")
_BOUND_INTERVAL = re.compile(r"^\s*([\[(])\s*([^,\s]+)\s*,\s*([^\])\s]+)\s*([\])])\s*$")


def _bound_number(text: str, spec: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"bounds {spec!r}: {text!r} is not a number (SI, or inf)") from None


@dataclass(frozen=True)
class Bounds:
    """The admissible range of a parameter: ``lo`` .. ``hi`` (SI), each end open or closed.

    Written as a string (:meth:`parse`): ``">0"`` (strictly positive), ``">=0"`` (non-negative),
    ``"<0"``, ``"<=0"``, or an interval ``"[0, 1]"``, ``"(0, 1]"``, ``"[-1, inf)"``. An infinite end is
    always open: a parameter's value is a finite number whatever its bounds.
    """

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = True
    hi_open: bool = True
    text: str = ""

    @classmethod
    def parse(cls, spec: str | Bounds | None) -> Bounds | None:
        """The :class:`Bounds` of ``spec`` (None stays None: any finite value). Raises ValueError."""
        if spec is None or isinstance(spec, Bounds):
            return spec
        if not isinstance(spec, str):
            raise ValueError(f"bounds must be a string such as \">0\", \">=0\" or \"[0, 1]\", got {spec!r}")
        m = _BOUND_ONE_SIDED.match(spec)
        if m:
            op, x = m.group(1), _bound_number(m.group(2), spec)
            if not math.isfinite(x):
                raise ValueError(f"bounds {spec!r}: the limit must be finite")
            if op[0] == ">":
                return cls(x, math.inf, op == ">", True, f"{op} {x:g}")
            return cls(-math.inf, x, True, op == "<", f"{op} {x:g}")
        m = _BOUND_INTERVAL.match(spec)
        if m:
            lo, hi = _bound_number(m.group(2), spec), _bound_number(m.group(3), spec)
            if math.isnan(lo) or math.isnan(hi) or not lo < hi:
                raise ValueError(f"bounds {spec!r}: expected an interval [lo, hi] with lo < hi")
            lo_open = m.group(1) == "(" or math.isinf(lo)
            hi_open = m.group(4) == ")" or math.isinf(hi)
            text = f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
            return cls(lo, hi, lo_open, hi_open, text)
        raise ValueError(f"bounds {spec!r}: expected \">0\", \">=0\", \"<0\", \"<=0\" (any finite limit) or an "
                         f"interval such as \"[0, 1]\" or \"(0, inf)\"")

    def contains(self, x: float) -> bool:
        """Whether the finite number ``x`` lies in the range."""
        return math.isfinite(x) and (x > self.lo if self.lo_open else x >= self.lo) \
            and (x < self.hi if self.hi_open else x <= self.hi)

    def mask(self, x: np.ndarray) -> np.ndarray:
        """:meth:`contains` of every element of an array (bool, same shape)."""
        import numpy as np

        with np.errstate(invalid="ignore"):
            ok = np.isfinite(x)
            ok &= (x > self.lo) if self.lo_open else (x >= self.lo)
            ok &= (x < self.hi) if self.hi_open else (x <= self.hi)
        return ok

    def describe(self, name: str) -> str:
        """``"I > 0"``, ``"e in [0, 1]"``: the range for a message."""
        return f"{name} {self.text}"


def out_of_range(where: str, decl: Param, si: float, unit: str, given: Any = None, default: bool = False) -> str:
    """The message for a parameter value outside its declared range (or not finite): names the parameter,
    the value as given and in SI, what was expected. ``where`` is the component's path or type;
    ``default``: the value is the declaration's default (a plugin's bug, not the user's)."""
    shown = f"{given!r} ({si:g} {unit})" if isinstance(given, str) else f"{si:g}" + (f" {unit}" if unit else "")
    if default:
        shown += " (its default)"
    what = f" ({decl.doc + ', ' if decl.doc else ''}in {unit or 'dimensionless'})"
    if not math.isfinite(si):
        expected = f"{decl.bounds.describe(decl.name)}, " if decl.bounds is not None else ""
        return (f"{where}: parameter {decl.name!r} = {shown} is not a finite number; expected {expected}a finite "
                f"value{what}")
    return (f"{where}: parameter {decl.name!r} = {shown} is out of range: expected "
            f"{decl.bounds.describe(decl.name)}{what}")


@dataclass(frozen=True)
class Param:
    """A parameter: name, SI unit (may hold ``{port.e}``/``{port.f}`` placeholders), default, doc.

    ``effect``: the parameter exists only when that effect is selected. ``bounds``: its admissible range
    (SI), a string read by :meth:`Bounds.parse`: ``">0"`` for a mass, inductance, capacitance or
    stiffness, ``">=0"`` for a resistance or damping (zero: an ideal short, no damping), ``"[0, 1]"``
    for a coefficient of restitution; None (the default) admits any finite value. Every value is
    checked against it when the model is compiled (and by ``set_param``), and a default must lie
    inside it (the contract kit checks that)::

        Param("m", "kg", 1.0, "mass", bounds=">0")
    """

    name: str
    unit: str = ""
    default: float | None = None
    doc: str = ""
    effect: str | None = None
    bounds: Bounds | str | None = None

    def __post_init__(self) -> None:
        # parsed once, when the class that declares it is defined: a bad spec fails at import
        object.__setattr__(self, "bounds", Bounds.parse(self.bounds))

    def check(self, si: float, where: str, unit: str = "", given: Any = None) -> None:
        """Raise :class:`ModelError` if the SI value ``si`` is not finite or out of :attr:`bounds`."""
        if not math.isfinite(si) or (self.bounds is not None and not self.bounds.contains(si)):
            raise ModelError(out_of_range(where, self, si, unit, given))


@dataclass(frozen=True)
class State:
    """A differential variable; ``initial`` is its default initial value (SI)."""

    name: str
    unit: str = ""
    initial: float = 0.0
    doc: str = ""
    effect: str | None = None


@dataclass(frozen=True)
class Var:
    """An internal algebraic variable; ``guess`` seeds consistent initialisation. ``error_test=False``
    marks a quantity derived from other unknowns, which the solver leaves out of its local error test:
    its accuracy is theirs, and a value near 0 computed from large ones (a velocity in a moving frame)
    would otherwise be held to atol alone."""

    name: str
    unit: str = ""
    guess: float = 0.0
    doc: str = ""
    effect: str | None = None
    error_test: bool = True


@dataclass(frozen=True)
class Mode:
    """A discrete state, changed only at events (e.g. a diode on/off); a float. ``unit``: the SI unit of a
    mode that holds a quantity (a velocity kept at an impact); none for a switch (the dimensional
    analysis then checks each equation with the mode at 0 and at 1)."""

    name: str
    initial: float = 0.0
    doc: str = ""
    unit: str = ""


def _real(name: str) -> sympy.Symbol:
    import sympy  # (here, not at the top: only deriving equations needs it)

    return sympy.Symbol(name, real=True)


class PortSymbols:
    """The symbols of one power port: ``e`` and ``f`` (a Symbol, or a tuple for vector ports)."""

    def __init__(self, name: str, size: int):
        es = tuple(_real(f"{name}_e{i}") for i in range(size))
        fs = tuple(_real(f"{name}_f{i}") for i in range(size))
        self.e = es[0] if size == 1 else es
        self.f = fs[0] if size == 1 else fs
        self.flat = es + fs


class Symbols:
    """The namespace handed to :meth:`Component.equations`.

    Attributes: one per port (``s.p.e``, ``s.p.f``; a signal port is one
    symbol), parameter, state, variable and mode; ``s.t`` is time;
    ``s.der(x)`` the time derivative of state x, or of a power port's effort or
    flow (a pin's potential: a charge-based capacitance writes its current as
    i = dQ(v)/dt = Q'(v) der(v), and the potential is then a differential
    variable of the model, shared with every component at that node);
    ``s.effects`` the active effects (a frozenset of names).
    """

    def __init__(self, ports: Sequence[tuple[PortSpec, int]], params: Sequence[str], states: Sequence[str],
                 variables: Sequence[str], modes: Sequence[str], effects: frozenset[str]):
        self.t = _real("t")
        self.effects = effects
        self.local: list[sympy.Symbol] = []  # unknowns of the instance, kernel order
        for spec, size in ports:
            if hasattr(self, spec.name):
                raise ModelError(f"the port name {spec.name!r} is used twice or is reserved")
            if isinstance(spec, Power):
                ps = PortSymbols(spec.name, size)
                setattr(self, spec.name, ps)
                self.local.extend(ps.flat)
            else:
                sym = _real(spec.name)
                setattr(self, spec.name, sym)
                self.local.append(sym)
        self.state_symbols = [_real(n) for n in states]
        self.derivatives = [_real(f"der_{n}") for n in states]
        self._der = dict(zip(self.state_symbols, self.derivatives))
        #: the power-port variables whose derivatives the equations use (in the order first asked for;
        #: their derivative symbols follow the states' in ``derivatives``)
        self.port_derivatives: list[sympy.Symbol] = []
        self._port_variables = {x for spec, _ in ports if isinstance(spec, Power)
                                for x in getattr(self, spec.name).flat}
        self.local.extend(self.state_symbols)
        var_syms = [_real(n) for n in variables]
        self.local.extend(var_syms)
        self.params = [_real(n) for n in params]
        self.modes = [_real(n) for n in modes]
        for sym in (*self.state_symbols, *var_syms, *self.params, *self.modes):
            if hasattr(self, sym.name):
                raise ModelError(f"the name {sym.name!r} is used twice (port, parameter, state, variable "
                                 f"or mode); each needs its own name")
            setattr(self, sym.name, sym)

    def der(self, x: sympy.Symbol) -> sympy.Symbol:
        """The time derivative of state ``x``, or of a power port's effort or flow ``x``."""
        d = self._der.get(x)
        if d is not None:
            return d
        if x in self._port_variables:
            d = self._der[x] = _real(f"der_{x.name}")
            self.derivatives.append(d)
            self.port_derivatives.append(x)
            return d
        raise ModelError(f"der({x}): only states and power-port variables have derivatives; states are "
                         f"{[str(s) for s in self.state_symbols]}")


class EventContext:
    """What :meth:`Component.on_event` sees: local values, modes and parameters (SI, as the run has
    them) by name; it may set ``modes[name]`` and ``reset[state] = value``."""

    def __init__(self, t: float, values: dict[str, float], modes: dict[str, float],
                 params: dict[str, float] | None = None):
        self.t = t
        self.values = values
        self.modes = modes
        self.params = params if params is not None else {}
        self.reset: dict[str, float] = {}
        self.stop = False
        self.message = ""


def tree_path(node: Any) -> str:
    """The dotted path of a component or word model from the root (the root itself has none)."""
    parts = []
    while node is not None and node.parent is not None:
        parts.append(node.name)
        node = node.parent
    return ".".join(reversed(parts))


def did_you_mean(name: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(name, list(options), n=3)
    return f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""


_SETTABLE: dict[Any, set[str]] = {}
#: per class without structural options: (its default_effects, their frozenset, the settable names or
#: None while no instance was given values), for instances made with default effects and no domain
_PLAIN: dict[type, tuple[Any, frozenset[str], set[str] | None]] = {}
#: the ``_domains`` of a component given no domain override (shared, never mutated)
_NO_DOMAINS: dict[str, str] = {}
_PORT_TABLES: dict[type, tuple[tuple[PortSpec, ...], dict[str, PortSpec]]] = {}


class _PortAttribute:
    """``component.<port>`` on the class: the instance's :class:`PortRef` (a non-data descriptor, so
    an instance attribute of the same name still wins)."""

    __slots__ = ("name", "spec", "ports")

    def __init__(self, spec: PortSpec, ports: tuple[PortSpec, ...]) -> None:
        self.name, self.spec, self.ports = spec.name, spec, ports

    def __get__(self, obj: Any, cls: type | None = None) -> Any:
        if obj is None:
            return self
        kind = type(obj)
        if not obj._domains and kind.ports is self.ports and kind.port_specs is _DECLARED_PORTS:
            return PortRef(obj, self.name, self.spec)
        return obj._port_ref(self.name)


def _port_table(cls: type) -> dict[str, PortSpec]:
    """A class's declared ports by name (what ``component.<port>`` looks up), empty for a class whose
    ``port_specs`` computes its ports; rebuilt if ``cls.ports`` is replaced."""
    entry = _PORT_TABLES.get(cls)
    if entry is None or entry[0] is not cls.ports:
        fixed = cls.port_specs is Component.port_specs
        entry = _PORT_TABLES[cls] = (cls.ports, {p.name: p for p in cls.ports} if fixed else {})
    return entry[1]


#: each class's default effects, checked once (a frozenset shared by its instances)
_DEFAULT_EFFECTS: dict[tuple[type, tuple[str, ...]], frozenset[str]] = {}


class Component:
    """Base of every component.

    Subclasses declare ``ports``, ``parameters``, ``states``, ``variables``,
    ``modes`` and ``effects`` (name -> description) as class attributes and
    define :meth:`equations`. An instance is made with parameter values and
    initial states by keyword (plain floats are SI; strings or pint
    quantities are converted and checked), and ``effects=`` to choose
    effects other than ``default_effects``.

    The equations must be as many as the instance's unknowns: one per power
    port pair, plus one per signal output, state and variable.
    """

    ports: ClassVar[tuple[PortSpec, ...]] = ()
    parameters: ClassVar[tuple[Param, ...]] = ()
    states: ClassVar[tuple[State, ...]] = ()
    variables: ClassVar[tuple[Var, ...]] = ()
    modes: ClassVar[tuple[Mode, ...]] = ()
    #: effect name -> description; a cross-domain effect (:class:`bondflow.effects.PortEffect`, e.g.
    #: ``{"thermal": HEAT_PORT}``) in place of the description gives the component its ports and equations
    effects: ClassVar[dict[str, Any]] = {}
    default_effects: ClassVar[tuple[str, ...]] = ()
    #: the ports that the active cross-domain effects add (:mod:`bondflow.effects`); none by default
    _extra_ports: tuple[Power, ...] = ()
    #: the highest BDF order that stays stable for this component's dynamics, or None for any: an
    #: undamped structural element has oscillatory modes far above the motion of interest, for which
    #: BDF orders 3 to 5 are unstable (they are not A-stable); orders 1 and 2 are
    max_order: ClassVar[int | None] = None
    #: 1 (or True) asks the solver for its filtered error estimate (``solve(error_filter=...)``): for
    #: components with undamped modes far faster than the motion of interest (a fine beam mesh),
    #: which the integration damps rather than resolves; 2 for the filter applied twice, which also
    #: damps the estimate of modes the step only half resolves (docs/solver.md, "Error filter")
    error_filter: ClassVar[int] = 0

    # the attributes every instance has, as slots (a subclass's own still go to its __dict__): the cyclic
    # garbage collector, which runs over every component while a large model is built, then reads each
    # instance's memory alone (a third less collector time building a 100,000-cell RC ladder)
    __slots__ = ("name", "parent", "_domains", "active_effects", "values", "__dict__", "__weakref__")

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        # ``component.<port>`` by ordinary attribute lookup (a miss that falls through to
        # ``__getattr__`` costs a microsecond, once per bond of a large model)
        for spec in cls.__dict__.get("ports", ()):
            if isinstance(getattr(spec, "name", None), str) and spec.name.isidentifier() \
                    and not any(spec.name in k.__dict__ for k in cls.__mro__):
                setattr(cls, spec.name, _PortAttribute(spec, cls.ports))

    def __init__(self, name: str | None = None, /, *, effects: Iterable[str] | None = None,
                 domain: str | dict[str, str] | None = None, **values: Any):
        self.name = name
        self.parent: Any = None
        cls = type(self)
        if effects is None and domain is None:
            # the common case, once per instance of a large model: default effects, no domain override
            fast = _PLAIN.get(cls)
            if fast is not None and fast[0] is cls.default_effects:
                self._domains = _NO_DOMAINS
                self.active_effects = fast[1]
                self.values = values
                settable = fast[2]
                if not values or (settable is not None and settable.issuperset(values)):
                    return
        self._domains = self._domain_override(domain) if domain is not None else _NO_DOMAINS
        defaults = self.default_effects
        if type(defaults) is not tuple:
            defaults = tuple(defaults)
        active = _DEFAULT_EFFECTS.get((cls, defaults)) if effects is None else None
        if active is None:
            dkey = (cls, defaults)
            chosen = tuple(self.default_effects) if effects is None else tuple(effects)
            offered = cls.offered_effects() if chosen else {}
            for eff in chosen:
                if eff not in offered:
                    raise ModelError(
                        f"{type(self).__name__}: unknown effect {eff!r}{did_you_mean(eff, offered)}; "
                        f"this component offers {sorted(offered) or 'no effects'}")
            active = frozenset(chosen)
            if effects is None:
                _DEFAULT_EFFECTS[dkey] = active
        self.active_effects = active
        self.values: dict[str, Any] = values
        extra = _effect_ports(cls, active) if active else ()
        if extra:
            self._extra_ports = extra
            self._all_ports = _ALL_PORTS.setdefault((cls.ports, extra), cls.ports + extra)
        plain = effects is None and domain is None and cls.options is Component.options and not extra
        if plain and cls not in _PLAIN:
            _PLAIN[cls] = (cls.default_effects, active, None)
        if values:
            key = (cls, active, self.options())
            settable = _SETTABLE.get(key)
            if settable is None:
                settable = _SETTABLE[key] = self.settable()
            if plain:
                _PLAIN[cls] = (cls.default_effects, active, settable)
            for key in values:
                if key not in settable:
                    raise ModelError(
                        f"{type(self).__name__}{' ' + repr(name) if name else ''}: unknown parameter {key!r}"
                        f"{did_you_mean(key, settable)}; it takes {sorted(settable) or 'none'}")

    @classmethod
    def offered_effects(cls) -> dict[str, Any]:
        """The effects a component of this class can take: its own (``effects``) and the cross-domain
        effects other plugins offer it (:func:`bondflow.effects.offered`), name -> description."""
        from .effects import offered

        return {**cls.effects, **offered(cls)}

    def port_effects(self) -> tuple[Any, ...]:
        """The active cross-domain effects (:class:`bondflow.effects.PortEffect`), in name order."""
        from .effects import port_effects_for

        return port_effects_for(type(self), self.active_effects) if self.active_effects else ()

    def residuals(self, s: Symbols) -> list[Any]:
        """What the compiler derives: :meth:`equations`, then those of the active cross-domain effects."""
        eqs = list(self.equations(s))
        for effect in self.port_effects():
            eqs += list(effect.equations(self, s))
        return eqs

    def unchecked_dimensions(self) -> tuple[str, ...]:
        """Names of parameters, states, variables or signals whose units the declarations cannot fix (a
        law given as text, with parameters as SI numbers): the contract kit's dimensional analysis lets
        them take any dimension. None by default."""
        return ()

    def settable(self) -> set[str]:
        """Names that can be given by keyword: parameters, initial states, variable guesses, modes."""
        return {p.name for p in self.active_parameters()} | {s.name for s in self.active_states()} \
            | {v.name for v in self.active_variables()} | {m.name for m in self.modes}

    # ----- declarations, filtered by the active effects -------------------------------------
    def _active(self, items: Iterable[Any]) -> list[Any]:
        return [x for x in items if getattr(x, "effect", None) is None or x.effect in self.active_effects]

    def active_parameters(self) -> list[Param]:
        return self._active(self.parameters)

    def active_states(self) -> list[State]:
        return self._active(self.states)

    def active_variables(self) -> list[Var]:
        return self._active(self.variables)

    def _domain_override(self, domain: str | dict[str, str] | None) -> dict[str, str]:
        """Domains given for generic ports: one name for all, or a dict port -> domain."""
        if domain is None:
            return {}
        generic = [p.name for p in type(self).ports if isinstance(p, Power) and p.domain is None]
        chosen = {p: domain for p in generic} if isinstance(domain, str) else dict(domain)
        for port, dom in chosen.items():
            if port not in generic:
                raise ModelError(f"{type(self).__name__}: domain given for {port!r}, which is not a generic "
                                 f"power port; generic ports are {generic}")
            get_domain(dom, f"{type(self).__name__}.{port}: ")
        return chosen

    def port_specs(self) -> tuple[PortSpec, ...]:
        if not self._domains:
            return self._all_ports if self._extra_ports else self.ports
        return tuple(Power(p.name, self._domains[p.name], p.doc) if p.name in self._domains else p
                     for p in self.ports) + self._extra_ports

    def port_spec(self, name: str) -> PortSpec:
        for p in self.port_specs():
            if p.name == name:
                return p
        names = [p.name for p in self.port_specs()]
        raise ModelError(f"{self.path or type(self).__name__}: no port {name!r}{did_you_mean(name, names)}; "
                         f"ports are {names}")

    def options(self) -> tuple:
        """Structural options that change the equations (part of the type key); none by default."""
        return ()

    # ----- equations ------------------------------------------------------------------------
    def equations(self, s: Symbols) -> list[sympy.Expr]:
        """The residuals, each = 0 (see the class docstring for the count)."""
        raise NotImplementedError(f"{type(self).__name__} defines no equations")

    def events(self, s: Symbols) -> list[tuple[sympy.Expr, int] | tuple[sympy.Expr, int, str]]:
        """Zero-crossing functions with their direction (-1 falling, +1 rising, 0 both), and optionally
        what each detects (a short phrase: "the gap closes"), which the results' event log shows as
        "path: phrase" (without one, "path: event i")."""
        return []

    def on_event(self, which: int, ctx: EventContext) -> None:
        """Called at event ``which`` of this instance; may change ``ctx.modes`` and ``ctx.reset``."""

    def stop_times(self, p: Mapping[str, float], t0: float, t_end: float) -> Iterable[float]:
        """Times [s] in (t0, t_end] that the solver must hit exactly and not step across: the corners of
        a piecewise input (a pulse's edges, a table's breakpoints), where the law's derivative jumps.
        ``p``: this instance's parameter values by name, SI, as the run has them (after any
        ``set_param``). None by default. The compiled DAE gathers them from its components
        (``CompiledDAE.stop_times``) and the solver adds them to its ``tstops``."""
        return ()

    def mode_initial(self, mode: Mode) -> float:
        """The value of ``mode`` at the start: as given by keyword, else the declared initial value."""
        return float(self.values.get(mode.name, mode.initial))

    # ----- naming ---------------------------------------------------------------------------
    @property
    def path(self) -> str:
        return tree_path(self)

    def __getattr__(self, name: str) -> PortRef:
        if name[:1] == "_":
            raise AttributeError(name)
        return self._port_ref(name)

    def _port_ref(self, name: str) -> PortRef:
        if not self._domains:
            spec = _port_table(type(self)).get(name)
            if spec is not None:
                return PortRef(self, name, spec)
        for p in type(self).port_specs(self):
            if p.name == name:
                return PortRef(self, name, p)
        raise AttributeError(f"{type(self).__name__} {self.path or ''} has no port or attribute {name!r}")

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.path or self.name or ''}>"

    # ----- values ---------------------------------------------------------------------------
    def si_value(self, decl: Param | State | Var | Mode, unit: str) -> float:
        """The SI value of a parameter / initial state, checked against ``unit``."""
        default = decl.default if isinstance(decl, Param) else getattr(decl, "initial", getattr(decl, "guess", 0.0))
        raw = self.values.get(decl.name, default)
        if raw is None:
            raise ModelError(f"{self.path or type(self).__name__}: parameter {decl.name!r} has no default and was "
                             f"not given (expected a value in {unit or 'dimensionless'})")
        what = "parameter" if isinstance(decl, Param) else "initial value of"
        return to_si(raw, unit, f"{self.path or type(self).__name__}: {what} {decl.name!r}")

    def check_values(self) -> None:
        """Check the units and ranges (:attr:`Param.bounds`) of values whose declared unit has no placeholder
        (early, at construction; the rest are checked when the model is compiled)."""
        for decl in (*self.active_parameters(), *self.active_states()):
            unit = decl.unit
            if "{" not in unit and decl.name in self.values:
                try:
                    si = self.si_value(decl, unit)
                except UnitError as exc:
                    raise UnitError(str(exc)) from None
                if isinstance(decl, Param):
                    decl.check(si, self.path or type(self).__name__, simplify_unit(unit), self.values[decl.name])


#: the base class's port_specs: a class that keeps it has exactly its declared ports (and those of its
#: active cross-domain effects, ``_extra_ports``)
_DECLARED_PORTS = Component.port_specs

_EFFECT_PORTS: dict[tuple[type, frozenset[str], int], tuple[Power, ...]] = {}
#: (declared ports, effect ports) -> both, one tuple shared by the instances (the compiler keys tables by it)
_ALL_PORTS: dict[tuple[tuple, tuple], tuple] = {}


def _effect_ports(cls: type, active: frozenset[str]) -> tuple[Power, ...]:
    """The ports the cross-domain effects among ``active`` add to a component of ``cls`` (cached per class,
    effects and state of the effect registry: a large model asks once per instance)."""
    from .effects import VERSION, port_effects_for

    key = (cls, active, VERSION[0])
    ports = _EFFECT_PORTS.get(key)
    if ports is None:
        ports = _EFFECT_PORTS[key] = tuple(p for e in port_effects_for(cls, active) for p in e.ports)
    return ports

__all__ = ["Component", "Param", "Bounds", "State", "Var", "Mode", "Power", "Signal", "Symbols", "EventContext",
           "ModelError", "did_you_mean"]
