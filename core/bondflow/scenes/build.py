"""A checked scene specification to a :class:`bondflow.Model`.

Component types are looked up by registered name through
:func:`bondflow.plugins.get_component`, which imports only the plugins that
provide them. Word models of the scene become nested :class:`Model`
instances. Effects are resolved per component (defaults, then the scene's
``[effects]``, then each enclosing instance's, then the component's own), so
the compiler generates only the equations and variables of the active
effects. Every error is a :class:`~.schema.SceneError` at the line that
caused it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from .. import plugins
from ..collector import collector_paused
from ..components import Component, ModelError, did_you_mean
from ..junctions import Junction, One, Zero
from ..models import Model
from ..ports import PortRef, get_domain
from ..units import UnitError
from .lines import Path
from .schema import Body, ComponentSpec, Connection, SceneError, SceneSpec, WordModelSpec


def close_to(name: str, options) -> str:
    """A did-you-mean, also catching a difference of case only (``r`` for ``R``)."""
    options = list(options)
    hint = did_you_mean(name, options)
    if hint:
        return hint
    same = [o for o in options if o.lower() == name.lower()]
    return f" (did you mean {' or '.join(repr(o) for o in same)}?)" if same else ""


@dataclass
class EffectScope:
    """Effects switched on/off for every component below a point of the tree (the scene, or an instance)."""

    label: str
    on: list[tuple[str, Path]]
    off: list[tuple[str, Path]]
    offered: set[str] = field(default_factory=set)


@dataclass
class Built:
    """The result of :func:`build_model`.

    ``model``: the root; ``leaves``: leaf path -> component; ``types``: instance path -> the type named in
    the scene; ``entries``: instance path -> its key path in the file; ``origins``: (leaf path, value
    name) -> where the value was given; ``providers``: registered type name -> providing distribution
    label (``"bondflow 0.1.0"``).
    """

    model: Model
    leaves: dict[str, Component]
    types: dict[str, str]
    entries: dict[str, Path]
    origins: dict[tuple[str, str], Path]
    providers: dict[str, str]
    word_models: dict[str, str] = field(default_factory=dict)
    #: leaf path -> the effects chosen for it (also for a registered word model, which keeps none itself)
    effects: dict[str, list[str]] = field(default_factory=dict)


_JUNCTION, _PLAIN, _OTHER = "junction", "plain", "other"


def _leaf_kind(cls: type) -> Any:
    """For :meth:`Builder.leaf`: ``_JUNCTION``; ``_PLAIN`` for a component class without effects; for a
    component class with effects, the list of its default effects; ``_OTHER`` for anything else (a
    registered word model)."""
    if not isinstance(cls, type) or not issubclass(cls, Component):
        return _OTHER
    if issubclass(cls, Junction):
        return _JUNCTION
    if not getattr(cls, "effects", None):
        return _PLAIN
    return list(cls.default_effects)


def _power_end(children: dict[str, Any], text: str) -> Any:
    """The common ends of a bond, found without preparing messages: a junction by its name, or a leaf
    component's power port ``"child.port"``; None for anything else (:meth:`Builder.endpoint` then)."""
    child = children.get(text)
    if child is not None:
        return child if isinstance(child, Junction) else None
    name, _, port = text.partition(".")
    child = children.get(name)
    if isinstance(child, Component) and not isinstance(child, Junction):
        for spec in child.port_specs():
            if spec.name == port:
                return PortRef(child, port, spec) if spec.kind == "power" else None
    return None


class _ModelType(Model):
    """Base of the Model subclasses made for a scene's word models (so reprs name the word model)."""


class Builder:
    def __init__(self, spec: SceneSpec):
        self.spec = spec
        self.src = spec.source
        self.leaves: dict[str, Component] = {}
        self.types: dict[str, str] = {}
        self.entries: dict[str, Path] = {}
        self.origins: dict[tuple[str, str], Path] = {}
        self.providers: dict[str, str] = {}
        self.classes: dict[str, type] = {}
        self.scopes: list[EffectScope] = []
        self.model_classes: dict[str, type] = {}
        self.effects: dict[str, list[str]] = {}
        self.kinds: dict[type, Any] = {}
        self.checked: set[tuple[Any, ...]] = set()

    def err(self, path: Path, msg: str) -> SceneError:
        return self.src.error(path, msg)

    # ----- types ------------------------------------------------------------------------------
    def resolve_type(self, c: ComponentSpec, where: str) -> WordModelSpec | type:
        if c.type in self.spec.models:
            return self.spec.models[c.type]
        if c.type in self.classes:
            return self.classes[c.type]
        tpath = c.path + ("type",)
        try:
            cls = plugins.get_component(c.type)
        except plugins.UnknownComponentError:
            names = sorted({*plugins.registry(), *self.spec.models})
            close = close_to(c.type, names)
            if not close:
                low = [n for n in names if n.lower() == c.type.lower()]
                close = f" (did you mean {low[0]!r}?)" if low else ""
            shown = ", ".join(names[:40]) + (", ..." if len(names) > 40 else "")
            raise self.err(tpath, f"{where}component {c.name!r}: unknown component type {c.type!r}{close}; expected "
                                  f"a registered component name or a word model of this scene; known: {shown} "
                                  f"(`bondflow plugins` lists them with their plugins)") from None
        except plugins.PluginError as exc:
            raise self.err(tpath, f"{where}component {c.name!r}: type {c.type!r}: {exc}") from None
        try:
            self.providers[c.type] = plugins.provider_of(c.type).label
        except plugins.PluginError:
            try:
                self.providers[c.type] = plugins.provider_of(cls).label
            except plugins.PluginError:
                self.providers[c.type] = "?"
        self.classes[c.type] = cls
        return cls

    # ----- values -----------------------------------------------------------------------------
    def subst(self, value: Any, path: Path, scope: dict[str, tuple[Any, Path]] | None, what: str) -> tuple[Any, Path]:
        if isinstance(value, str) and value.startswith("$"):
            ref = value[1:].strip()
            if scope is None:
                raise self.err(path, f"{what}: {value!r} refers to a word-model parameter, but this component is "
                                     f"not inside a word model; give a value such as \"10 ohm\"")
            if ref not in scope:
                raise self.err(path, f"{what}: {value!r}: the word model has no parameter {ref!r}"
                                     f"{close_to(ref, scope)}; its parameters are {sorted(scope) or 'none'}")
            return scope[ref]
        return value, path

    def effects_for(self, cls: type, c: ComponentSpec, chain: list[EffectScope], where: str) -> list[str] | None:
        offered = dict(getattr(cls, "effects", {}) or {})
        active = list(getattr(cls, "default_effects", ()))
        for scope in chain:
            scope.offered |= set(offered)
            for name, _ in scope.on:
                if name in offered and name not in active:
                    active.append(name)
            for name, _ in scope.off:
                if name in active:
                    active.remove(name)
        own = c.effects
        epath = c.path + ("effects",)

        def check(name: str, p: Path) -> None:
            if name not in offered:
                raise self.err(p, f"{where}component {c.name!r} ({c.type}): unknown effect {name!r}"
                                  f"{close_to(name, offered)}; {c.type} offers "
                                  f"{', '.join(sorted(offered)) or 'no effects'}")

        if isinstance(own, list):
            for i, name in enumerate(own):
                check(name, epath + (i,))
            active = list(dict.fromkeys(own))
        elif isinstance(own, dict):
            for i, name in enumerate(own.get("on", [])):
                check(name, epath + ("on", i))
                if name not in active:
                    active.append(name)
            for i, name in enumerate(own.get("off", [])):
                check(name, epath + ("off", i))
                if name in active:
                    active.remove(name)
        return active

    def leaf(self, cls: type, c: ComponentSpec, scope: dict[str, tuple[Any, Path]] | None,
             chain: list[EffectScope], inst: str, where: str, switched: bool = True) -> Component:
        """The component of entry ``c``; ``switched``: whether a scope of ``chain`` switches effects."""
        # the common entry, once per component of a large flat scene: a component class (or a junction
        # without values) given only values, no $-references, its effects the class's defaults (no effect
        # scope switches any); anything else, or any error, takes the general path and its messages
        if c.domain is None and c.effects is None:
            kind = self.kinds.get(cls)
            if kind is None:
                kind = self.kinds[cls] = _leaf_kind(cls)
            values, path, origins = c.values, c.path, self.origins
            for k, v in values.items():
                if type(v) is str and v[:1] == "$":
                    break
                origins[(inst, k)] = path + (k,)
            else:
                if kind is _JUNCTION and not values:
                    return cls()
                if kind is _PLAIN or (type(kind) is list and not switched):
                    try:
                        comp = cls(**values)
                        if kind is not _PLAIN:
                            self.effects[inst] = list(kind)
                        self.check_once(comp, values)
                        return comp
                    except Exception:  # noqa: BLE001 (made again below, for its message)
                        pass
        return self._leaf(cls, c, scope, chain, inst, where)

    def check_once(self, comp: Component, values: dict[str, Any]) -> None:
        """``comp.check_values()``, once per class, effects and values: the check of a component depends
        only on them (no parent yet, no domain override), and a large scene repeats a few."""
        try:
            key = (type(comp), comp.active_effects, *values.items())
            if key in self.checked:
                return
        except TypeError:  # (a value that is not hashable: checked every time)
            comp.check_values()
            return
        comp.check_values()
        self.checked.add(key)

    def _leaf(self, cls: type, c: ComponentSpec, scope: dict[str, tuple[Any, Path]] | None,
              chain: list[EffectScope], inst: str, where: str) -> Component:
        """:meth:`leaf`, every case with its messages."""
        values: dict[str, Any] = {}
        origins = self.origins
        for k, v in c.values.items():
            if type(v) is str and v.startswith("$"):  # a word-model parameter (its messages made here only)
                values[k], origins[(inst, k)] = self.subst(v, c.path + (k,), scope,
                                                           f"{where}component {c.name!r}: {k}")
            else:
                values[k], origins[(inst, k)] = v, c.path + (k,)
        label = f"{where}component {c.name!r} ({c.type})"
        kwargs: dict[str, Any] = {}
        if c.domain is not None:
            kwargs["domain"] = c.domain
        if issubclass(cls, Junction):
            if values:
                k = next(iter(values))
                raise self.err(c.path + (k,), f"{label}: a junction takes no parameters, got {k!r}; it takes only "
                                              f"'domain'")
            if c.effects:
                raise self.err(c.path + ("effects",), f"{label}: a junction has no effects")
            if isinstance(c.domain, dict):
                raise self.err(c.path + ("domain",), f"{label}: domain must be one domain name for a junction")
        elif c.effects is not None or getattr(cls, "effects", None):  # (a class without effects has none to choose)
            effects = self.effects_for(cls, c, chain, where)
            if getattr(cls, "effects", None):  # components without effects may not take the keyword
                self.effects[inst] = list(effects or ())
                # a component of the class's default effects is made without the keyword (as in Python): its
                # effects are then the set the class shares among such instances
                if not (issubclass(cls, Component) and effects == list(cls.default_effects)):
                    kwargs["effects"] = effects
        if c.domain is not None:
            doms = c.domain.items() if isinstance(c.domain, dict) else [(None, c.domain)]
            for port, dom in doms:
                p = c.path + (("domain", port) if port else ("domain",))
                if not isinstance(dom, str):
                    raise self.err(p, f"{label}: domain must be a domain name, got {dom!r}")
                try:
                    get_domain(dom)
                except KeyError:
                    from ..ports import DOMAINS

                    if plugins.load_domain(dom) and dom in DOMAINS:  # a domain a plugin declares
                        continue

                    raise self.err(p, f"{label}: unknown domain {dom!r}{close_to(dom, DOMAINS)}; known domains: "
                                      f"{', '.join(sorted(DOMAINS))}") from None
        try:
            comp = cls(**kwargs, **values)
        except ModelError as exc:
            raise self._value_error(exc, c, label, values, inst) from None
        except UnitError as exc:
            raise self._value_error(exc, c, label, values, inst) from None
        except KeyError as exc:  # e.g. a domain a plugin should have registered
            raise self.err(c.path, f"{label}: {exc.args[0] if exc.args else exc}") from None
        except TypeError as exc:
            msg = str(exc)
            m = re.search(r"missing \d+ required keyword-only arguments?: (.*)", msg)
            if m:
                raise self.err(c.path, f"{label}: missing {m.group(1)} (a required argument of {c.type})") from None
            m = re.search(r"unexpected keyword argument '(\w+)'", msg)
            if m:
                raise self.err(c.path + (m.group(1),), f"{label}: {c.type} takes no argument {m.group(1)!r}") from None
            raise self.err(c.path, f"{label}: cannot make a {c.type} from the values given: {msg}") from None
        except (ValueError, ArithmeticError) as exc:  # (a plugin's constructor refusing a value in its own words)
            raise self.err(c.path, f"{label}: cannot make a {c.type} from the values given: "
                                   f"{type(exc).__name__}: {exc}") from None
        try:
            if isinstance(comp, Component):  # a registered word model checks its own values when built
                if c.domain is None:
                    self.check_once(comp, values)
                else:
                    comp.check_values()
        except (UnitError, ModelError) as exc:  # (wrong units; out of range or not finite)
            raise self._value_error(exc, c, label, values, inst) from None
        return comp

    def _value_error(self, exc: Exception, c: ComponentSpec, label: str, values: dict[str, Any],
                     inst: str) -> SceneError:
        origin = {k: self.origins[(inst, k)] for k in values}
        msg = str(exc)
        m = re.search(r"unknown parameter '(\w+)'", msg)
        if m:
            key = m.group(1)
            cls = self.classes.get(c.type)
            decl = next((d for d in (*getattr(cls, "parameters", ()), *getattr(cls, "states", ()),
                                     *getattr(cls, "variables", ())) if d.name == key), None)
            if decl is not None and getattr(decl, "effect", None):
                return self.err(c.path + (key,), f"{label}: {key!r} belongs to the effect {decl.effect!r}, which is "
                                                 f"off for this component; switch it on (effects = {{ on = "
                                                 f"[\"{decl.effect}\"] }}) or remove {key!r}")
            rest = msg[m.end():]
            if not rest.startswith(" (did you mean"):
                cls_ = self.classes.get(c.type)
                names = [d.name for d in (*getattr(cls_, "parameters", ()), *getattr(cls_, "states", ()))]
                rest = close_to(key, names) + rest
            return self.err(c.path + (key,), f"{label}: unknown parameter {key!r}{rest}")
        m = re.search(r"(?:parameter|initial value of) '(\w+)'", msg)
        if m and m.group(1) in values:
            key = m.group(1)
            text = msg.split(f"'{key}'", 1)[1].lstrip(": ")
            if text.startswith("= "):  # (a value out of range: the message gives it as given and in SI)
                return self.err(origin.get(key, c.path + (key,)), f"{label}: parameter {key} {text}")
            return self.err(origin.get(key, c.path + (key,)), f"{label}: {key} = {values[key]!r}: {text}")
        m = re.search(r"unknown effect '(\w+)'", msg)
        if m:
            return self.err(c.path + ("effects",), f"{label}: {msg.split(': ', 1)[-1]}")
        return self.err(c.path, f"{label}: {msg}")

    # ----- bodies -----------------------------------------------------------------------------
    def fill(self, model: Model, body: Body, scope: dict[str, tuple[Any, Path]] | None, chain: list[EffectScope],
             prefix: str, stack: tuple[str, ...], where: str) -> None:
        switched = any(s.on or s.off for s in chain)
        entries, types, leaves, classes, add = self.entries, self.types, self.leaves, self.classes, model.add
        for name, c in body.components.items():
            target = classes.get(c.type) or self.resolve_type(c, where)  # (a cached class is no word model's name)
            inst = prefix + name
            entries[inst] = c.path
            types[inst] = c.type
            if isinstance(target, WordModelSpec):
                if target.name in stack:
                    raise self.err(c.path + ("type",), f"{where}component {name!r}: word model {target.name!r} "
                                                       f"contains itself ({' -> '.join(stack + (target.name,))})")
                add(name, self.instance(target, c, scope, chain, inst, stack))
            else:
                leaves[inst] = add(name, self.leaf(target, c, scope, chain, inst, where, switched))
        used: dict[tuple[int, str], Path | Connection] = {}
        for node in body.nodes:
            refs = []
            for i, p in enumerate(node.ports):
                conn = Connection(p, p, node.path + (i,))
                ref = self.endpoint(model, p, conn, "power", where)
                if isinstance(ref, Junction):
                    raise self.err(conn.path, f"{where}node {node.name!r}: {p!r} is a junction; bond it to the node "
                                              f"instead (bonds = [\"{p} -> {node.name}\"])")
                self.claim(used, ref, p, conn.path, "bonded")
                refs.append(ref)
            if node.name in model.children:
                raise self.err(node.path, f"{where}node {node.name!r}: the name is already taken by a component")
            try:
                if node.domain is None:
                    model.node(*refs, name=node.name)
                else:
                    dom = get_domain(node.domain, f"node {node.name!r}: ")
                    junction = model.add(node.name, (Zero if dom.node == "0" else One)(domain=dom.name))
                    for ref in refs:
                        model.connect(junction, ref)
            except KeyError as exc:
                raise self.err(node.path[:-1] + ("domain",), f"{where}{exc.args[0]}") from None
            except ModelError as exc:
                msg = str(exc).split(": ", 1)[-1]
                if "cannot tell the domain" in msg:
                    msg += (f"; no port here fixes it: give it, e.g. {node.name} = {{ ports = [...], "
                            f"domain = \"electrical\" }}")
                raise self.err(node.path, f"{where}node {node.name!r}: {msg}") from None
        power_end = _power_end
        children, connect = model.children, model.connect
        for conn in body.bonds:
            a = power_end(children, conn.a)
            if a is None:
                a = self.endpoint(model, conn.a, conn, "power", where)
            b = power_end(children, conn.b)
            if b is None:
                b = self.endpoint(model, conn.b, conn, "power", where)
            self.claim(used, a, conn.a, conn, "bonded")
            self.claim(used, b, conn.b, conn, "bonded")
            try:
                connect(a, b)
            except ModelError:
                self.connect(model, a, b, conn, where)  # (raises, with the bond's line)
        for conn in body.signals:
            a = self.endpoint(model, conn.a, conn, "signal", where)
            b = self.endpoint(model, conn.b, conn, "signal", where)
            if a.spec.direction != "out":
                raise self.err(conn.path, f"{where}signal {conn.a} -> {conn.b}: {conn.a} is a signal input; a signal "
                                          f"goes from an output to an input")
            if b.spec.direction != "in":
                raise self.err(conn.path, f"{where}signal {conn.a} -> {conn.b}: {conn.b} is a signal output; a signal "
                                          f"goes from an output to an input")
            self.claim(used, b, conn.b, conn.path, "linked")
            self.connect(model, a, b, conn, where)

    def claim(self, used: dict[tuple[int, str], Path | Connection], end: Any, text: str, at: Path | Connection,
              verb: str) -> None:
        """Note that ``end`` is taken at ``at`` (a path, or a bond, whose path is made only for an error); raise
        if it already was (``used``: where)."""
        if isinstance(end, Junction):
            return
        key = (id(end.owner), end.name)
        if key in used:
            first, path = (x.path if isinstance(x, Connection) else x for x in (used[key], at))
            raise self.err(path, f"port {text} is {verb} twice (first at line {self.src.line(first)}); a port "
                                 f"carries one bond: join three or more ports with a junction or a node "
                                 f"([connections] nodes = {{ n1 = [...] }})" if verb == "bonded" else
                           f"signal input {text} is linked twice (first at line {self.src.line(first)}); an "
                           f"input takes one signal")
        used[key] = at

    def connect(self, model: Model, a: Any, b: Any, conn: Connection, where: str) -> None:
        try:
            model.connect(a, b)
        except ModelError as exc:
            raise self.err(conn.path, f"{where}{conn.a} -> {conn.b}: {str(exc).split(': ', 1)[-1]}") from None

    def endpoint(self, model: Model, text: str, conn: Connection, kind: str, where: str) -> Any:
        parts = text.split(".")
        node: Any = model
        if len(parts) == 2:  # the common case, "child.port": no messages to prepare
            child = model.children.get(parts[0])
            if isinstance(child, Component) and not isinstance(child, Junction):
                for spec in child.port_specs():
                    if spec.name == parts[1]:
                        if spec.kind != kind:
                            break  # reported below
                        return PortRef(child, parts[1], spec)
        elif len(parts) == 1 and kind == "power":  # the other common case, a junction by its name
            child = model.children.get(text)
            if isinstance(child, Junction):
                return child
        here = f"{where}{conn.a} -> {conn.b}" if conn.a != conn.b else f"{where}{text}"
        for i, part in enumerate(parts):
            last = i == len(parts) - 1
            done = ".".join(parts[:i])
            if isinstance(node, Junction):
                raise self.err(conn.path, f"{here}: {done!r} is a junction; bond the junction itself ({done!r}), "
                                          f"which makes a new bond position")
            if isinstance(node, Model):
                if part in node.children:
                    node = node.children[part]
                    continue
                if part in node.exposed and last:
                    node = PortRef(node, part)
                    break
                options = [*node.children, *node.exposed]
                inside = f"word model instance {done!r} ({type(node).__name__})" if done else "the scene"
                raise self.err(conn.path, f"{here}: no component or port {part!r} in {inside}"
                                          f"{close_to(part, options)}; it has {', '.join(options) or 'nothing'}")
            # a leaf component
            ports = [p.name for p in node.port_specs()]
            if part not in ports:
                raise self.err(conn.path, f"{here}: component {done!r} ({self.types.get(done, type(node).__name__)}) "
                                          f"has no port {part!r}{close_to(part, ports)}; its ports are "
                                          f"{', '.join(ports) or 'none'}")
            if not last:
                raise self.err(conn.path, f"{here}: {'.'.join(parts[:i + 1])!r} is a port; nothing lies below it")
            node = PortRef(node, part)
        if isinstance(node, Junction):
            if kind == "signal":
                raise self.err(conn.path, f"{here}: {text!r} is a junction, not a signal port")
            return node
        if isinstance(node, Model):
            ports = sorted(node.exposed)
            raise self.err(conn.path, f"{here}: {text!r} is a word-model instance, not a port; name one of its "
                                      f"ports: {', '.join(f'{text}.{p}' for p in ports) or '(it exposes none)'}")
        if isinstance(node, Component):
            ports = [p.name for p in node.port_specs()]
            raise self.err(conn.path, f"{here}: {text!r} is a component, not a port; name one of its ports: "
                                      f"{', '.join(f'{text}.{p}' for p in ports)}")
        spec_kind = node.spec.kind
        if spec_kind != kind:
            other = "signals" if spec_kind == "signal" else "bonds"
            raise self.err(conn.path, f"{here}: {text} is a {spec_kind} port; list it under [connections] {other}")
        return node

    def instance(self, wm: WordModelSpec, c: ComponentSpec, scope: dict[str, tuple[Any, Path]] | None,
                 chain: list[EffectScope], inst: str, stack: tuple[str, ...]) -> Model:
        params: dict[str, tuple[Any, Path]] = {k: (v, wm.path + ("parameters", k)) for k, v in wm.parameters.items()}
        for k, v in c.values.items():
            if k not in params:
                raise self.err(c.path + (k,), f"component {c.name!r}: word model {wm.name} has no parameter {k!r}"
                                              f"{close_to(k, params)}; its parameters are "
                                              f"{', '.join(sorted(params)) or 'none'}")
            params[k] = self.subst(v, c.path + (k,), scope, f"component {c.name!r}: {k}")
        if c.domain is not None:
            raise self.err(c.path + ("domain",), f"component {c.name!r}: a word-model instance takes no domain")
        sub_chain = list(chain)
        if isinstance(c.effects, list):
            raise self.err(c.path + ("effects",), f"component {c.name!r}: a word-model instance takes effects = "
                                                  f"{{ on = [...], off = [...] }}, not an exact list")
        if isinstance(c.effects, dict):
            scope_e = EffectScope(f"instance {inst!r}", [(n, c.path + ("effects", "on", i))
                                                         for i, n in enumerate(c.effects.get("on", []))],
                                  [(n, c.path + ("effects", "off", i)) for i, n in enumerate(c.effects.get("off", []))])
            scope_e.offered = self.offered_in(wm, stack + (wm.name,))
            self.check_scope(scope_e)
            self.scopes.append(scope_e)
            sub_chain.append(scope_e)
        cls = self.model_classes.get(wm.name)
        if cls is None:
            cls = self.model_classes[wm.name] = type(wm.name, (_ModelType,), {"__doc__": wm.description})
        sub = cls(c.name)
        self.fill(sub, wm, params, sub_chain, inst + ".", stack + (wm.name,), f"word model {wm.name}: ")
        for pname, target in wm.ports.items():
            p = wm.path + ("ports", pname)
            conn = Connection(target, target, p)
            end = self.endpoint(sub, target, conn, "power", f"word model {wm.name}: port {pname}: ")
            try:
                sub.expose(pname, end)
            except ModelError as exc:
                raise self.err(p, f"word model {wm.name}: port {pname!r}: {exc}") from None
        return sub

    # ----- overrides by path ------------------------------------------------------------------
    def overrides(self, table: dict[str, tuple[Any, Path]], what: str) -> None:
        for dotted, (value, p) in table.items():
            label = "--set" if p == ("--set",) else f"[{what}]"
            comp_path, _, key = dotted.rpartition(".")
            comp = self.leaves.get(comp_path)
            if comp is None:
                if comp_path in self.types:
                    raise self.err(p, f"{label} {dotted!r}: {comp_path!r} is a word-model instance "
                                      f"({self.types[comp_path]}); set its parameters on the instance "
                                      f"({comp_path.rpartition('.')[2]} = {{ type = \"{self.types[comp_path]}\", "
                                      f"{key} = ... }}) or name a component inside it")
                raise self.err(p, f"{label} {dotted!r}: no component {comp_path!r} in the scene"
                                  f"{close_to(comp_path, self.leaves)}")
            if p == ("--set",):
                names = sorted(comp.settable())
                kind = "parameter or initial value"
            elif what == "parameters":
                names = [d.name for d in comp.active_parameters()]
                kind = "parameter"
            else:
                names = [d.name for d in (*comp.active_states(), *comp.active_variables(), *comp.modes)]
                kind = "state"
            if key not in names:
                raise self.err(p, f"{label} {dotted!r}: component {comp_path!r} ({self.types[comp_path]}) has no "
                                  f"{kind} {key!r}{close_to(key, names)}; its {kind}s are "
                                  f"{', '.join(names) or 'none'}")
            comp.values[key] = value
            self.origins[(comp_path, key)] = p
            try:
                comp.check_values()
            except (UnitError, ModelError) as exc:
                text = str(exc).split(f"'{key}'", 1)[-1].lstrip(": ")
                raise self.err(p, f"{label} {dotted!r} = {value!r}: {text}") from None

    def offered_in(self, body: Body, stack: tuple[str, ...] = (), where: str = "") -> set[str]:
        """Every effect offered by a component below ``body`` (looking types up, constructing nothing)."""
        out: set[str] = set()
        for c in body.components.values():
            target = self.resolve_type(c, where)
            if isinstance(target, WordModelSpec):
                if target.name not in stack:
                    out |= self.offered_in(target, stack + (target.name,), f"word model {target.name}: ")
            else:
                out |= set(getattr(target, "effects", {}) or {})
        return out

    def check_scope(self, scope: EffectScope) -> None:
        for name, p in (*scope.on, *scope.off):
            if name not in scope.offered:
                raise self.err(p, f"{scope.label}: effect {name!r} is offered by no component in it"
                                  f"{close_to(name, scope.offered)}; its components offer "
                                  f"{', '.join(sorted(scope.offered)) or 'no effects'}")

    def check_scopes(self) -> None:
        for scope in self.scopes:
            for name, p in (*scope.on, *scope.off):
                if name not in scope.offered:
                    raise self.err(p, f"{scope.label}: effect {name!r} is offered by no component in it"
                                      f"{close_to(name, scope.offered)}; its components offer "
                                      f"{', '.join(sorted(scope.offered)) or 'no effects'}")

    def build(self) -> Built:
        with collector_paused():
            return self._build()

    def _build(self) -> Built:
        root = Model(self.spec.name if self.spec.name.isidentifier() else None)
        scene_scope = EffectScope("[effects]", self.spec.effects_on, self.spec.effects_off)
        if scene_scope.on or scene_scope.off:
            scene_scope.offered = self.offered_in(self.spec)
            self.check_scope(scene_scope)
        self.scopes.append(scene_scope)
        self.fill(root, self.spec, None, [scene_scope], "", (), "")
        self.overrides(self.spec.parameters, "parameters")
        self.overrides(self.spec.initial, "initial")
        self.check_scopes()
        return Built(root, self.leaves, self.types, self.entries, self.origins, self.providers,
                     {k: v.description for k, v in self.spec.models.items()}, self.effects)


def build_model(spec: SceneSpec) -> Built:
    """Build the scene's model (not compiled). Raises :class:`SceneError`."""
    return Builder(spec).build()


_VALUE_ERR = re.compile(r"^([\w.]+): (?:parameter|initial value of) '(\w+)'")


def compile_error(exc: Exception, built: Built, spec: SceneSpec) -> SceneError:
    """A compile error (ModelError, UnitError, StructuralError) as a SceneError at the best line."""
    msg = str(exc.args[0]) if isinstance(exc, KeyError) and exc.args else str(exc)
    from .describe import _pretty  # equations in the components' own names (port.e, not port_e0)

    msg = re.sub(r"([\w.]+) \((\w+): (.*?) = 0\)",
                 lambda m_: f"{m_.group(1)} ({m_.group(2)}: {_pretty(m_.group(3), built.leaves.get(m_.group(1)))} = 0)",
                 msg)
    m = _VALUE_ERR.match(msg)
    if m and m.group(1) in built.entries:
        path, key = m.group(1), m.group(2)
        what = "parameter" if "parameter" in msg[:m.end()] else "initial value of"
        text = f"component {path!r} ({built.types.get(path, '?')}): {what} {key}{msg[m.end():]}"
        where = built.origins.get((path, key), built.entries[path])
        if where == ("--set",):  # (given on the command line: no line of the file to point at)
            text = f"--set {path}.{key}: {text}"
        return spec.source.error(where, text)
    for path in sorted(built.entries, key=len, reverse=True):
        if re.search(rf"(?<![\w.]){re.escape(path)}(?![\w])", msg):
            return spec.source.error(built.entries[path], msg)
    return SceneError(spec.source.file, None, msg)
