"""``bondflow plugins``: the installed plugins and their components; ``bondflow plugins show NAME``.

``bondflow plugins`` imports every usable plugin (each in isolation) to list its components' ports,
parameters (units, defaults), states and effects, and prints any load error. ``--names`` reads the
entry-point metadata only and imports nothing. ``bondflow plugins show NAME`` documents one component:
its docstring, declarations and equations (derived by the kernel builder, as the compiler sees them).
"""

from __future__ import annotations

import argparse
from typing import Any

import sympy

from .. import plugins
from ..components import Component
from ..ports import DOMAINS, Power


def add_parser(subparsers: Any) -> None:
    p = subparsers.add_parser("plugins", help="list installed plugins and their components",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("--names", action="store_true",
                   help="only plugin and component names, from metadata (imports no plugin)")
    p.add_argument("--strict", action="store_true", help="exit with status 1 if any plugin failed to load")
    p.set_defaults(func=run_list)
    sub = p.add_subparsers(dest="plugins_command")
    show = sub.add_parser("show", help="document one component (ports, parameters, effects, equations)")
    show.add_argument("name", help="a registered component name, e.g. C or Resistor")
    show.add_argument("--effects", default=None,
                      help="comma-separated effects to show the equations for (default: its default effects)")
    show.add_argument("--domain", default="electrical",
                      help="domain assumed for generic ports when showing units (default: electrical)")
    show.set_defaults(func=run_show)


# ----- describing a component ---------------------------------------------------------------------
def _fmt_default(v: Any) -> str:
    return "required" if v is None else repr(v)


def port_lines(cls: type) -> list[str]:
    out = []
    for p in cls.ports:
        if isinstance(p, Power):
            if p.domain is None:
                what = "power, generic (domain from the bond)"
            else:
                d = DOMAINS.get(p.domain)
                units = (f" [{', '.join(d.effort_units)} / {', '.join(d.flow_units)}]" if d else "")
                what = f"power, {p.domain}{units}"
        else:
            what = f"signal {p.direction}" + (f" [{p.unit}]" if p.unit else " [1]")
        out.append(f"{p.name}: {what}" + (f" - {p.doc}" if p.doc else ""))
    return out


def port_units(cls: type, domain: str) -> dict[str, tuple[str, str]]:
    """Port name -> (effort unit, flow unit), generic ports taken as ``domain`` (scalar ports only)."""
    out = {}
    for p in cls.ports:
        if isinstance(p, Power):
            d = DOMAINS.get(p.domain or domain)
            if d is not None and d.size == 1:
                out[p.name] = (d.effort_units[0], d.flow_units[0])
    return out


def decl_lines(items: Any, value_attr: str, units: dict[str, tuple[str, str]] | None = None,
               domain: str = "") -> list[str]:
    from ..units import fill_placeholders, simplify_unit

    out = []
    for d in items:
        val = getattr(d, value_attr, None)
        eff = f" (effect {d.effect})" if getattr(d, "effect", None) else ""
        unit = d.unit or "1"
        if units and "{" in d.unit:
            filled = simplify_unit(fill_placeholders(d.unit, units))
            if "{" not in filled:
                unit += f" = {filled or '1'} in {domain}"
        rng = f", {d.bounds.describe(d.name)}" if getattr(d, "bounds", None) is not None else ""
        out.append(f"{d.name} [{unit}] = {_fmt_default(val)}{rng}{eff}" + (f" - {d.doc}" if d.doc else ""))
    return out


def _prototype(cls: type, effects: list[str] | None, domain: str) -> Component | None:
    try:
        kw: dict[str, Any] = {}
        if any(isinstance(p, Power) and p.domain is None for p in cls.ports):
            kw["domain"] = domain
        return cls(effects=effects, **kw) if effects is not None else cls(**kw)
    except Exception:
        return None


def _pretty(kernel_symbols: list[sympy.Symbol]) -> dict[sympy.Symbol, sympy.Symbol]:
    """Readable names: port_e0 -> port.e, der_q -> q'."""
    ren = {}
    for sym in kernel_symbols:
        n = sym.name
        if n.startswith("der_"):
            ren[sym] = sympy.Symbol(f"{n[4:]}'")
    return ren


def equation_lines(cls: type, effects: list[str] | None = None, domain: str = "electrical") -> list[str]:
    """The residuals (each = 0) of ``cls`` for ``effects``, as the compiler derives them."""
    from ..compile.kernels import Kernel
    from ..junctions import Junction

    if issubclass(cls, Junction):
        return [line.strip() for line in (cls.__doc__ or "").splitlines()[:1]]
    proto = _prototype(cls, effects, domain)
    if proto is None:
        return ["(the equations depend on construction arguments; see the docstring)"]
    sizes = tuple(DOMAINS[p.domain].size if isinstance(p, Power) and p.domain in DOMAINS else 1
                  for p in proto.port_specs())
    try:
        k = Kernel(proto, sizes)
    except Exception as exc:  # shown, not raised: documentation must not fail on a bad component
        return [f"(cannot derive the equations: {type(exc).__name__}: {exc})"]
    names = {}
    for lv, sym in zip(k.local, _local_symbols(k)):
        names[sym] = sympy.Symbol(lv.name)
    out = []
    for e in k.symbolic:
        ren = dict(names)
        ren.update(_pretty(sorted(e.free_symbols, key=str)))
        out.append(f"0 = {sympy.sstr(e.xreplace(ren))}")
    return out


def _local_symbols(k: Any) -> list[sympy.Symbol]:
    """The symbols of ``k.local`` as ``Symbols`` names them (port p, pair i: p_e{i} / p_f{i})."""
    syms = []
    for lv in k.local:
        if lv.kind in ("effort", "flow"):
            syms.append(sympy.Symbol(f"{lv.port}_{'e' if lv.kind == 'effort' else 'f'}{lv.index}", real=True))
        else:
            syms.append(sympy.Symbol(lv.name, real=True))
    return syms


def describe(name: str, effects: list[str] | None = None, domain: str = "electrical") -> str:
    """The documentation of component ``name`` as text (what ``bondflow plugins show`` prints)."""
    cls = plugins.get_component(name)
    info = plugins.provider_of(name)
    lines = [f"{name}  ({cls.__module__}.{cls.__qualname__}, from {info.label})", ""]
    doc = (cls.__doc__ or "").strip()
    if doc:
        import inspect

        lines += [inspect.cleandoc(cls.__doc__ or ""), ""]
    if not issubclass(cls, Component):
        return "\n".join(lines + _word_model_lines(cls)).rstrip() + "\n"
    lines += _section("Ports", port_lines(cls))
    pu = port_units(cls, domain)
    lines += _section("Parameters", decl_lines(cls.parameters, "default", pu, domain))
    lines += _section("States", decl_lines(cls.states, "initial", pu, domain))
    lines += _section("Variables", decl_lines(cls.variables, "guess", pu, domain))
    lines += _section("Modes", [f"{m.name} = {m.initial}" + (f" - {m.doc}" if m.doc else "") for m in cls.modes])
    eff = [f"{e}{' (default)' if e in cls.default_effects else ''}: {d}" for e, d in cls.effects.items()]
    lines += _section("Effects", eff)
    chosen = effects if effects is not None else list(cls.default_effects)
    generic = any(isinstance(p, Power) and p.domain is None for p in cls.ports)
    title = f"Equations (effects: {', '.join(chosen) or 'none'}" + (f"; generic ports as {domain})" if generic else ")")
    lines += _section(title, equation_lines(cls, effects, domain), empty="none")
    return "\n".join(lines).rstrip() + "\n"


def _section(title: str, items: list[str], empty: str = "none") -> list[str]:
    return [f"{title}:", *("  " + x for x in items)] if items else [f"{title}: {empty}"]


def _word_model_lines(cls: type) -> list[str]:
    """A registered word model (a Model subclass): its construction keywords with their defaults."""
    import inspect

    try:
        sig = inspect.signature(cls.__init__)
    except (TypeError, ValueError):
        return ["word model"]
    kws = [f"{p.name} = {p.default!r}" if p.default is not inspect.Parameter.empty else f"{p.name} (required)"
           for p in sig.parameters.values() if p.kind is inspect.Parameter.KEYWORD_ONLY]
    more = [p.name for p in sig.parameters.values() if p.kind is inspect.Parameter.VAR_KEYWORD]
    return ["word model (bondflow.Model): ports and parameters in its docstring",
            f"keywords: {', '.join(kws) or 'none'}" + (f", **{more[0]}" if more else "")]


def summary_lines(cls: type) -> list[str]:
    """Short listing of one component for ``bondflow plugins``."""
    if not issubclass(cls, Component):
        return _word_model_lines(cls)
    ports = ", ".join(f"{p.name} ({p.domain or 'generic'})" if isinstance(p, Power) else
                      f"{p.name} (signal {p.direction}{' ' + p.unit if p.unit else ''})" for p in cls.ports)
    params = ", ".join(f"{d.name} [{d.unit or '1'}] = {_fmt_default(d.default)}"
                       + (f" ({d.bounds.text})" if d.bounds is not None else "") for d in cls.parameters)
    states = ", ".join(f"{d.name} [{d.unit or '1'}]" for d in cls.states)
    out = [f"ports: {ports or 'none'}", f"parameters: {params or 'none'}"]
    if states:
        out.append(f"states: {states}")
    if cls.effects:
        out.append("effects: " + ", ".join(f"{e}{'*' if e in cls.default_effects else ''}" for e in cls.effects))
    return out


# ----- the commands -------------------------------------------------------------------------------
def run_list(args: argparse.Namespace) -> int:
    infos = plugins.list_plugins(load=not args.names)
    failed = 0
    for w in plugins.warnings():
        print(f"warning: {w}")
    for info in infos:
        print(f"{info.label}  plugin {info.name!r} ({info.module})  [{info.status}]")
        if info.error:
            failed += 1
            print(f"  ERROR: {info.error}")
        for p in info.problems:
            print(f"  warning: {p}")
        for name in info.components:
            print(f"  {name}")
            if args.names or info.status != "loaded":
                continue
            try:
                cls = plugins.get_component(name)
            except plugins.PluginError as exc:
                print(f"    ERROR: {exc}")
                continue
            for line in summary_lines(cls):
                print(f"    {line}")
    if not infos:
        print("no bondflow plugins found")
    return 1 if (failed and args.strict) else 0


def run_show(args: argparse.Namespace) -> int:
    effects = None if args.effects is None else [e.strip() for e in args.effects.split(",") if e.strip()]
    try:
        print(describe(args.name, effects, args.domain), end="")
    except (plugins.PluginError, KeyError) as exc:
        print(f"bondflow plugins show: {exc}")
        return 1
    return 0
