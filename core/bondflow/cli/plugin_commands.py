"""``bondflow plugins``: the installed plugins and their components; ``bondflow plugins show NAME``.

``bondflow plugins`` prints the listing from entry-point metadata and imports no plugin: each plugin's
distribution, version, short name, module and status (``not loaded`` until asked), its component names,
and the warnings about names two distributions share. ``--load`` imports every usable plugin (each in
isolation) to list its components' ports, parameters (units, defaults, ranges), states and effects, and
prints any load error. ``--names`` prints the names alone. ``--strict`` exits with status 1 on any
warning, problem or load failure. ``bondflow plugins show NAME`` documents one component: its docstring,
declarations and equations (derived by the kernel builder, as the compiler sees them), as text or, with
``--format md``, as a Markdown reference.
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from .. import plugins
from ..ports import DOMAINS, Power

if TYPE_CHECKING:  # pragma: no cover
    import sympy

    from ..components import Component


def add_parser(subparsers: Any) -> None:
    p = subparsers.add_parser("plugins", help="list installed plugins and their components",
                              description=__doc__.split("\n\n")[1])
    p.add_argument("--names", action="store_true", help="only plugin and component names (from metadata)")
    p.add_argument("--load", action="store_true",
                   help="import every usable plugin to show its components' ports, parameters and effects")
    p.add_argument("--strict", action="store_true",
                   help="exit with status 1 on any warning, problem of a plugin or load failure")
    p.set_defaults(func=run_list)
    sub = p.add_subparsers(dest="plugins_command")
    show = sub.add_parser("show", help="document one component (ports, parameters, effects, equations)")
    show.add_argument("name", help="a registered component name, e.g. C or Resistor")
    show.add_argument("--effects", default=None,
                      help="comma-separated effects to show the equations for (default: its default effects)")
    show.add_argument("--domain", default="electrical",
                      help="domain assumed for generic ports when showing units (default: electrical)")
    show.add_argument("--format", choices=("text", "md"), default="text",
                      help="text (default) or md: a Markdown reference (tables of ports, parameters with units "
                           "and ranges, states; the equations)")
    show.set_defaults(func=run_show)


# ----- describing a component ---------------------------------------------------------------------
def _fmt_default(v: Any) -> str:
    return "required" if v is None else repr(v)


def port_lines(cls: type) -> list[str]:
    out = []
    for p in _ports_with_effects(cls):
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


def _ports_with_effects(cls: type) -> list[Any]:
    """The declared ports, then those the cross-domain effects it offers add (each said so in its doc)."""
    from ..effects import port_effect

    out = list(cls.ports)
    for name in cls.offered_effects() if hasattr(cls, "offered_effects") else ():
        effect = port_effect(cls, name)
        for p in effect.ports if effect is not None else ():
            out.append(Power(p.name, p.domain, f"{p.doc + '; ' if p.doc else ''}with effect {name}", p.pin))
    return out


def port_units(cls: type, domain: str) -> dict[str, tuple[str, str]]:
    """Port name -> (effort unit, flow unit), generic ports taken as ``domain`` (scalar ports only)."""
    out = {}
    for p in _ports_with_effects(cls):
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
    import sympy

    ren = {}
    for sym in kernel_symbols:
        n = sym.name
        if n.startswith("der_"):
            ren[sym] = sympy.Symbol(f"{n[4:]}'")
    return ren


def equation_lines(cls: type, effects: list[str] | None = None, domain: str = "electrical") -> list[str]:
    """The residuals (each = 0) of ``cls`` for ``effects``, as the compiler derives them."""
    import sympy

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
    import sympy

    syms = []
    for lv in k.local:
        if lv.kind in ("effort", "flow"):
            syms.append(sympy.Symbol(f"{lv.port}_{'e' if lv.kind == 'effort' else 'f'}{lv.index}", real=True))
        else:
            syms.append(sympy.Symbol(lv.name, real=True))
    return syms


def describe(name: str, effects: list[str] | None = None, domain: str = "electrical") -> str:
    """The documentation of component ``name`` as text (what ``bondflow plugins show`` prints)."""
    from ..components import Component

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
    eff = [f"{e}{' (default)' if e in cls.default_effects else ''}: {d}" for e, d in cls.offered_effects().items()]
    lines += _section("Effects", eff)
    chosen = effects if effects is not None else list(cls.default_effects)
    generic = any(isinstance(p, Power) and p.domain is None for p in cls.ports)
    title = f"Equations (effects: {', '.join(chosen) or 'none'}" + (f"; generic ports as {domain})" if generic else ")")
    lines += _section(title, equation_lines(cls, effects, domain), empty="none")
    return "\n".join(lines).rstrip() + "\n"


def _md_cell(text: Any) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ") or " "


def _md_table(head: list[str], rows: list[list[Any]]) -> list[str]:
    if not rows:
        return ["none", ""]
    return ["| " + " | ".join(head) + " |", "|" + "|".join(" --- " for _ in head) + "|",
            *("| " + " | ".join(_md_cell(c) for c in r) + " |" for r in rows), ""]


def describe_markdown(name: str, effects: list[str] | None = None, domain: str = "electrical") -> str:
    """The reference of component ``name`` in Markdown (``bondflow plugins show NAME --format md``): where
    it comes from, its docstring's summary, tables of its ports (domain, effort and flow units), parameters
    (SI unit, default, range, effect), states, variables, modes and effects, and its equations as the
    compiler derives them."""
    import inspect

    from ..components import Component
    from ..units import fill_placeholders, simplify_unit

    cls = plugins.get_component(name)
    info = plugins.provider_of(name)
    doc = inspect.cleandoc(cls.__doc__ or "")
    summary = doc.split("\n\n")[0].replace("\n", " ") if doc else ""
    out = [f"## {name}", "", f"`{cls.__module__}.{cls.__qualname__}`, from {info.label} (plugin `{info.name}`)", ""]
    if summary:
        out += [summary, ""]
    if not issubclass(cls, Component):
        return "\n".join(out + [f"- {x}" for x in _word_model_lines(cls)]) + "\n"
    pu = port_units(cls, domain)

    def unit(u: str) -> str:
        if "{" in u:
            filled = simplify_unit(fill_placeholders(u, pu))
            return f"{u} ({filled or '1'} in {domain})" if "{" not in filled else u
        return u or "1"

    ports = []
    for p in _ports_with_effects(cls):
        if isinstance(p, Power):
            d = DOMAINS.get(p.domain or domain)
            units = [", ".join(d.effort_units), ", ".join(d.flow_units)] if d else ["?", "?"]
            ports.append([f"`{p.name}`", "power", p.domain or f"generic ({domain} here)", *units, p.doc])
        else:
            ports.append([f"`{p.name}`", f"signal {p.direction}", "", unit(p.unit), "", p.doc])
    out += ["### Ports", "", *_md_table(["port", "kind", "domain", "effort", "flow", "description"], ports)]
    params = [[f"`{d.name}`", unit(d.unit), _fmt_default(d.default),
               d.bounds.describe(d.name) if d.bounds is not None else "any finite value", d.effect or "", d.doc]
              for d in cls.parameters]
    out += ["### Parameters", "", *_md_table(["name", "unit", "default", "range", "effect", "description"], params)]
    for title, items, attr in (("States", cls.states, "initial"), ("Variables", cls.variables, "guess")):
        rows = [[f"`{d.name}`", unit(d.unit), getattr(d, attr), d.effect or "", d.doc] for d in items]
        out += [f"### {title}", "", *_md_table(["name", "unit", attr, "effect", "description"], rows)]
    if cls.modes:
        out += ["### Modes", "", *_md_table(["name", "initial", "description"],
                                            [[f"`{m.name}`", m.initial, m.doc] for m in cls.modes])]
    eff = [[f"`{e}`", "yes" if e in cls.default_effects else "", d] for e, d in cls.offered_effects().items()]
    out += ["### Effects", "", *_md_table(["effect", "default", "description"], eff)]
    chosen = effects if effects is not None else list(cls.default_effects)
    out += [f"### Equations (effects: {', '.join(chosen) or 'none'})", "", "Each residual is zero:", "", "```text",
            *equation_lines(cls, effects, domain), "```", ""]
    return "\n".join(out)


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
    """Short listing of one component for ``bondflow plugins --load``."""
    from ..components import Component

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
    offered = cls.offered_effects()
    if offered:
        out.append("effects: " + ", ".join(f"{e}{'*' if e in cls.default_effects else ''}" for e in offered))
    return out


# ----- the commands -------------------------------------------------------------------------------
def _clash_note(name: str, info: plugins.PluginInfo, infos: list[plugins.PluginInfo]) -> str:
    others = [i.label for i in infos if i is not info and name in i.declared and i.status in ("not loaded", "loaded")]
    return f"  (clash: also declared by {' and '.join(others)})" if others and info.status in ("not loaded", "loaded") \
        else ""


def run_list(args: argparse.Namespace) -> int:
    """``bondflow plugins``: the listing from metadata (``--load``: imports each usable plugin first)."""
    infos = plugins.list_plugins(load=args.load)
    warnings = plugins.warnings()
    for w in warnings:
        print(f"warning: {w}")
    trouble = bool(warnings)
    for info in infos:
        print(f"{info.label}  plugin {info.name!r} ({info.module})  [{info.status}]")
        if info.error:
            trouble = True
            print(f"  ERROR: {info.error}")
        for p in info.problems:
            trouble = True
            print(f"  warning: {p}")
        if args.names:
            print(f"  {', '.join(info.components) or 'no components'}")
            continue
        for name in info.components:
            print(f"  {name}{_clash_note(name, info, infos)}")
            if info.status != "loaded":
                continue  # (not imported: `--load` shows the ports and parameters)
            try:
                cls = plugins.get_component(name)
            except plugins.PluginError as exc:
                print(f"    ERROR: {exc}")
                continue
            for line in summary_lines(cls):
                print(f"    {line}")
    if not infos:
        print("no bondflow plugins found")
    elif not args.load and not args.names and any(i.status == "not loaded" for i in infos):
        print("(not loaded: read from metadata; `bondflow plugins --load` imports each plugin to show its "
              "components' ports, parameters and effects)")
    return 1 if (trouble and args.strict) else 0


def run_show(args: argparse.Namespace) -> int:
    """``bondflow plugins show NAME``: one component's documentation (``--format md``: Markdown)."""
    effects = None if args.effects is None else [e.strip() for e in args.effects.split(",") if e.strip()]
    try:
        text = (describe_markdown if args.format == "md" else describe)(args.name, effects, args.domain)
    except (plugins.PluginError, KeyError) as exc:
        print(f"bondflow plugins show: {exc}")
        return 1
    print(text, end="")
    return 0
