"""Reading a scene file: TOML to checked specifications, every error with file and line.

The format is documented in docs/scene-format.md. :func:`read_scene` parses the
text (``tomllib``), maps keys to lines (:mod:`.lines`) and checks the shape of
every table: known keys, the right types, ``"A -> B"`` connections. It does
not look up component types or units; :mod:`.build` does that, reporting its
errors through the same :class:`SceneError`.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

from ..collector import collector_paused
from ..components import did_you_mean
from .lines import LineMap, Path


class SceneError(ValueError):
    """A bad scene: ``file``, ``line`` (1-based, or None) and what is wrong; ``str()`` is
    ``FILE:LINE: message``."""

    def __init__(self, file: str, line: int | None, message: str):
        self.file, self.line, self.message = file, line, message
        super().__init__(f"{file}:{line}: {message}" if line else f"{file}: {message}")


@dataclass
class Source:
    """The file a scene came from and its line map; ``error(path, msg)`` makes a SceneError."""

    file: str
    lines: LineMap

    def line(self, path: Path) -> int | None:
        return self.lines.line(path)

    def error(self, path: Path, message: str) -> SceneError:
        return SceneError(self.file, self.line(path), message)


@dataclass
class ComponentSpec:
    """One entry of a ``components`` table: ``name = { type = ..., ... }``.

    ``values``: every key other than type/effects/domain (parameters, initial
    values, structural arguments), as given; ``path``: its key path in the file.
    """

    name: str
    type: str
    values: dict[str, Any]
    effects: list[str] | dict[str, list[str]] | None
    domain: str | dict[str, str] | None
    path: Path


@dataclass(slots=True)
class Connection:
    """``"a -> b"``: power (or signal) from ``a`` to ``b``; ``path`` locates the string: ``at``, or with an
    ``index``, item ``index`` of the array at ``at``."""

    a: str
    b: str
    at: Path
    index: int | None = None

    @property
    def path(self) -> Path:
        # (made when asked for, on an error's path: a tuple per bond of a large scene, kept, would cost
        # its making and the cyclic collector's pass over it)
        return self.at if self.index is None else self.at + (self.index,)


@dataclass
class NodeSpec:
    """``name = [ports]`` or ``name = { ports = [...], domain = "..." }`` (``path`` locates the port list)."""

    name: str
    ports: list[str]
    path: Path
    domain: str | None = None


@dataclass
class Body:
    """What a scene and a word model both hold: components and connections."""

    components: dict[str, ComponentSpec] = field(default_factory=dict)
    bonds: list[Connection] = field(default_factory=list)
    signals: list[Connection] = field(default_factory=list)
    nodes: list[NodeSpec] = field(default_factory=list)


@dataclass
class WordModelSpec(Body):
    name: str = ""
    description: str = ""
    parameters: dict[str, Any] = field(default_factory=dict)
    ports: dict[str, str] = field(default_factory=dict)
    path: Path = ()


@dataclass
class SimulationSpec:
    """``t_end`` and the output-times choice as given (converted in :mod:`.run`); ``options`` are
    passed to :func:`bondflow.solver.solve`."""

    t_end: Any = None
    rtol: float = 1e-6
    atol: float = 1e-8
    points: int | None = None
    interval: Any = None
    times: list[Any] | None = None
    options: dict[str, Any] = field(default_factory=dict)


@dataclass
class ExpressionSpec:
    name: str
    expr: str
    unit: str | None
    path: Path


@dataclass
class OutputSpec:
    record: list[tuple[str, Path]] | None = None
    expressions: list[ExpressionSpec] = field(default_factory=list)
    plot: bool | list[list[str]] = True


@dataclass
class SceneSpec(Body):
    """A whole scene file, checked for shape."""

    source: Source = None  # type: ignore[assignment]
    name: str = ""
    description: str = ""
    models: dict[str, WordModelSpec] = field(default_factory=dict)
    parameters: dict[str, tuple[Any, Path]] = field(default_factory=dict)
    initial: dict[str, tuple[Any, Path]] = field(default_factory=dict)
    effects_on: list[tuple[str, Path]] = field(default_factory=list)
    effects_off: list[tuple[str, Path]] = field(default_factory=list)
    simulation: SimulationSpec = field(default_factory=SimulationSpec)
    outputs: OutputSpec = field(default_factory=OutputSpec)
    #: the ``[sweep]`` table, read by :func:`bondflow.sweeps.spec.from_table` (None without one)
    sweep: Any = None


TOP_KEYS = ("scene", "components", "connections", "parameters", "initial", "effects", "models", "simulation",
            "outputs", "sweep")
CONNECTION_KEYS = ("bonds", "signals", "nodes")
MODEL_KEYS = ("description", "parameters", "ports", "components", "connections")
SOLVER_OPTIONS = {"max_step": "time", "h0": "time", "max_order": int, "max_steps": int, "index2": str,
                  "linear_solver": str, "initialize": bool, "tstops": list,
                  "error_filter": object}  # (true, false, "auto" or a number of passes: checked by validation)
SIM_KEYS = ("t_end", "rtol", "atol", "points", "interval", "times", *SOLVER_OPTIONS)
RESERVED = ("type", "effects", "domain")


#: a well-formed connection, "a.b -> c" (names of ASCII letters, digits and '_'; anything else, a name of
#: other letters included, takes the checks of _Reader.connection)
_NAME = r"[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)*"
_CONNECTION = re.compile(rf"[ \t]*({_NAME})[ \t]*->[ \t]*({_NAME})[ \t]*")


def _type_name(v: Any) -> str:
    return {str: "a string", bool: "a boolean", int: "an integer", float: "a number", list: "a list",
            dict: "a table"}.get(type(v), type(v).__name__)


class _Reader:
    def __init__(self, src: Source):
        self.src = src

    def err(self, path: Path, msg: str) -> SceneError:
        return self.src.error(path, msg)

    def table(self, v: Any, path: Path, what: str) -> dict[str, Any]:
        if not isinstance(v, dict):
            raise self.err(path, f"{what} must be a table, got {_type_name(v)} {v!r}")
        return v

    def keys(self, d: dict[str, Any], allowed: tuple[str, ...], path: Path, what: str) -> None:
        for k in d:
            if k not in allowed:
                raise self.err(path + (k,), f"unknown key {k!r} in {what}{did_you_mean(k, allowed)}; "
                                            f"expected one of {', '.join(allowed)}")

    def string(self, v: Any, path: Path, what: str) -> str:
        if not isinstance(v, str):
            raise self.err(path, f"{what} must be a string, got {_type_name(v)} {v!r}")
        return v

    def strings(self, v: Any, path: Path, what: str) -> list[str]:
        if not isinstance(v, list):
            raise self.err(path, f"{what} must be a list of strings, got {_type_name(v)} {v!r}")
        return [self.string(x, path + (i,), f"{what}[{i}]") for i, x in enumerate(v)]

    # ----- components and connections ---------------------------------------------------------
    def component(self, name: str, v: Any, path: Path) -> ComponentSpec:
        # the common entry, once per component of a large scene, checked without making the messages:
        # a table with a string type, no effects and at most a domain name
        if type(v) is dict and type(v.get("type")) is str and "effects" not in v and name.isidentifier():
            domain = v.get("domain")
            if domain is None or type(domain) is str:
                values = v.copy()
                del values["type"]
                values.pop("domain", None)
                return ComponentSpec(name, v["type"], values, None, domain, path)
        return self._component(name, v, path)

    def _component(self, name: str, v: Any, path: Path) -> ComponentSpec:
        """:meth:`component`, every check with its message."""
        if not name.isidentifier():
            raise self.err(path, f"component name {name!r} must be an identifier (letters, digits, '_', "
                                 f"not starting with a digit)")
        if isinstance(v, str):
            raise self.err(path, f"component {name!r}: expected a table such as {{ type = {v!r} }}, "
                                 f"got the string {v!r}")
        d = self.table(v, path, f"component {name!r}")
        if "type" not in d:
            raise self.err(path, f"component {name!r} has no 'type' (the registered component name or a word "
                                 f"model of this scene, e.g. type = \"R\")")
        typ = self.string(d["type"], path + ("type",), f"component {name!r}: type")
        effects = d.get("effects")
        if effects is not None:
            epath = path + ("effects",)
            if isinstance(effects, list):
                effects = self.strings(effects, epath, f"component {name!r}: effects")
            elif isinstance(effects, dict):
                self.keys(effects, ("on", "off"), epath, f"component {name!r}: effects")
                effects = {k: self.strings(x, epath + (k,), f"component {name!r}: effects.{k}")
                           for k, x in effects.items()}
            else:
                raise self.err(epath, f"component {name!r}: effects must be a list of effect names (the exact "
                                      f"set) or a table {{ on = [...], off = [...] }}, got {_type_name(effects)}")
        domain = d.get("domain")
        if domain is not None and not isinstance(domain, (str, dict)):
            raise self.err(path + ("domain",), f"component {name!r}: domain must be a domain name or a table "
                                               f"port -> domain, got {_type_name(domain)}")
        values = {k: x for k, x in d.items() if k not in RESERVED}
        return ComponentSpec(name, typ, values, effects, domain, path)

    def connections(self, items: list[Any], path: Path, key: str, target: list[Connection]) -> None:
        """The ``"FROM -> TO"`` strings of ``bonds`` or ``signals`` at ``path`` into ``target``: each
        matched by one regular expression, the messages made only for an item that fails it."""
        match = _CONNECTION.fullmatch
        append = target.append
        for i, x in enumerate(items):
            m = match(x) if type(x) is str else None
            if m is not None:
                append(Connection(m.group(1), m.group(2), path, i))
            else:
                append(self.connection(x, path + (i,), f"{key}[{i}]", key))

    def connection(self, v: Any, path: Path, what: str, kind: str) -> Connection:
        s = self.string(v, path, what)
        parts = [p.strip() for p in s.split("->")]
        if len(parts) != 2 or not all(parts):
            raise self.err(path, f"{what}: expected \"FROM -> TO\" (e.g. \"src.port -> j\"), got {s!r}")
        for p in parts:
            if not all(x.isidentifier() for x in p.split(".")):
                raise self.err(path, f"{what}: {p!r} is not a dotted path of names (in {s!r})")
        return Connection(parts[0], parts[1], path)

    def body(self, d: dict[str, Any], path: Path, body: Body, where: str) -> None:
        comps = d.get("components", {})
        cpath = path + ("components",)
        comps = self.table(comps, cpath, f"{where}components")
        for name, v in comps.items():
            body.components[name] = self.component(name, v, cpath + (name,))
        conns = d.get("connections", {})
        kpath = path + ("connections",)
        conns = self.table(conns, kpath, f"{where}connections")
        self.keys(conns, CONNECTION_KEYS, kpath, f"{where}[connections]")
        for key, target in (("bonds", body.bonds), ("signals", body.signals)):
            if key in conns:
                items = conns[key]
                if not isinstance(items, list):
                    raise self.err(kpath + (key,), f"{key} must be a list of \"FROM -> TO\" strings, got "
                                                   f"{_type_name(items)}")
                self.connections(items, kpath + (key,), key, target)
        if "nodes" in conns:
            npath = kpath + ("nodes",)
            nodes = self.table(conns["nodes"], npath, "nodes")
            for nname, ports in nodes.items():
                if not nname.isidentifier():
                    raise self.err(npath + (nname,), f"node name {nname!r} must be an identifier")
                domain = None
                if isinstance(ports, dict):
                    self.keys(ports, ("ports", "domain"), npath + (nname,), f"node {nname!r}")
                    if "domain" in ports:
                        domain = self.string(ports["domain"], npath + (nname, "domain"), f"node {nname!r}: domain")
                    ps = self.strings(ports.get("ports", []), npath + (nname, "ports"), f"node {nname!r}: ports")
                    ppath = npath + (nname, "ports")
                else:
                    ps = self.strings(ports, npath + (nname,), f"node {nname!r}")
                    ppath = npath + (nname,)
                if len(ps) < 2:
                    raise self.err(npath + (nname,), f"node {nname!r} joins two or more ports, got {len(ps)}")
                body.nodes.append(NodeSpec(nname, ps, ppath, domain))

    def word_model(self, name: str, v: Any, path: Path) -> WordModelSpec:
        if not name.isidentifier():
            raise self.err(path, f"word model name {name!r} must be an identifier")
        d = self.table(v, path, f"word model {name!r}")
        self.keys(d, MODEL_KEYS, path, f"word model {name!r}")
        spec = WordModelSpec(name=name, path=path)
        spec.description = self.string(d.get("description", ""), path + ("description",), "description")
        spec.parameters = dict(self.table(d.get("parameters", {}), path + ("parameters",), "parameters"))
        ports = self.table(d.get("ports", {}), path + ("ports",), "ports")
        spec.ports = {k: self.string(x, path + ("ports", k), f"port {k!r}") for k, x in ports.items()}
        self.body(d, path, spec, f"word model {name!r}: ")
        return spec

    # ----- the rest ---------------------------------------------------------------------------
    def simulation(self, d: dict[str, Any]) -> SimulationSpec:
        path = ("simulation",)
        self.keys(d, SIM_KEYS, path, "[simulation]")
        sim = SimulationSpec()
        if "t_end" not in d:
            raise self.err(path, "[simulation] has no t_end (the end time, e.g. t_end = \"2 s\")")
        sim.t_end = d["t_end"]
        for key in ("rtol", "atol"):
            if key in d:
                x = d[key]
                if isinstance(x, bool) or not isinstance(x, (int, float)) or not x > 0:
                    raise self.err(path + (key,), f"{key} must be a positive number, got {x!r}")
                setattr(sim, key, float(x))
        chosen = [k for k in ("points", "interval", "times") if k in d]
        if len(chosen) > 1:
            raise self.err(path + (chosen[1],), f"give at most one of points, interval, times; got "
                                                f"{' and '.join(chosen)}")
        if "points" in d:
            x = d["points"]
            if isinstance(x, bool) or not isinstance(x, int) or x < 2:
                raise self.err(path + ("points",), f"points must be an integer >= 2, got {x!r}")
            sim.points = x
        if "interval" in d:
            sim.interval = d["interval"]
        if "times" in d:
            if not isinstance(d["times"], list) or not d["times"]:
                raise self.err(path + ("times",), f"times must be a non-empty list of times, got {d['times']!r}")
            sim.times = d["times"]
        for key, kind in SOLVER_OPTIONS.items():
            if key not in d:
                continue
            x = d[key]
            if kind is int and (isinstance(x, bool) or not isinstance(x, int)):
                raise self.err(path + (key,), f"{key} must be an integer, got {x!r}")
            if kind is str and not isinstance(x, str):
                raise self.err(path + (key,), f"{key} must be a string, got {x!r}")
            if kind is bool and not isinstance(x, bool):
                raise self.err(path + (key,), f"{key} must be true or false, got {x!r}")
            if kind is list and not isinstance(x, list):
                raise self.err(path + (key,), f"{key} must be a list of times (e.g. [\"1 ms\", \"2 ms\"]), "
                                              f"got {x!r}")
            sim.options[key] = x
        return sim

    def outputs(self, d: dict[str, Any]) -> OutputSpec:
        path = ("outputs",)
        self.keys(d, ("record", "expressions", "plot"), path, "[outputs]")
        out = OutputSpec()
        if "record" in d:
            names = self.strings(d["record"], path + ("record",), "record")
            out.record = [(n, path + ("record", i)) for i, n in enumerate(names)]
        exprs = self.table(d.get("expressions", {}), path + ("expressions",), "expressions")
        for name, v in exprs.items():
            epath = path + ("expressions", name)
            if not name.isidentifier():
                raise self.err(epath, f"expression name {name!r} must be an identifier")
            if isinstance(v, dict):
                self.keys(v, ("expr", "unit"), epath, f"expression {name!r}")
                if "expr" not in v:
                    raise self.err(epath, f"expression {name!r} has no 'expr'")
                out.expressions.append(ExpressionSpec(name, self.string(v["expr"], epath + ("expr",), "expr"),
                                                      self.string(v.get("unit", ""), epath + ("unit",), "unit"),
                                                      epath))
            else:
                out.expressions.append(ExpressionSpec(name, self.string(v, epath, f"expression {name!r}"),
                                                      None, epath))
        if "plot" in d:
            p = d["plot"]
            if isinstance(p, bool):
                out.plot = p
            elif isinstance(p, list) and all(isinstance(x, list) for x in p):
                out.plot = [self.strings(x, path + ("plot", i), f"plot panel {i}") for i, x in enumerate(p)]
            else:
                raise self.err(path + ("plot",), f"plot must be true, false or a list of panels (lists of "
                                                 f"recorded names), got {p!r}")
        return out

    def by_path(self, d: Any, key: str) -> dict[str, tuple[Any, Path]]:
        t = self.table(d, (key,), f"[{key}]")
        out = {}

        def walk(d: dict[str, Any], prefix: str, p: Path) -> None:
            for k, v in d.items():
                if isinstance(v, dict):  # dotted keys (c.q = ...) or tables (c = { q = ... })
                    walk(v, f"{prefix}{k}.", p + (k,))
                else:
                    out[f"{prefix}{k}"] = (v, p + (k,))

        walk(t, "", (key,))
        return out

    def scene(self, data: dict[str, Any], default_name: str) -> SceneSpec:
        self.keys(data, TOP_KEYS, (), "the scene (top-level tables)")
        spec = SceneSpec(source=self.src)
        head = self.table(data.get("scene", {}), ("scene",), "[scene]")
        self.keys(head, ("name", "description"), ("scene",), "[scene]")
        spec.name = self.string(head.get("name", default_name), ("scene", "name"), "name")
        spec.description = self.string(head.get("description", ""), ("scene", "description"), "description")
        models = self.table(data.get("models", {}), ("models",), "[models]")
        for name, v in models.items():
            spec.models[name] = self.word_model(name, v, ("models", name))
        self.body(data, (), spec, "")
        if not spec.components:
            raise self.err(("components",), "the scene has no components (add a [components] table, e.g. "
                                            "r = { type = \"R\", R = \"10 ohm\" })")
        spec.parameters = self.by_path(data.get("parameters", {}), "parameters")
        spec.initial = self.by_path(data.get("initial", {}), "initial")
        eff = self.table(data.get("effects", {}), ("effects",), "[effects]")
        self.keys(eff, ("on", "off"), ("effects",), "[effects]")
        for key, target in (("on", spec.effects_on), ("off", spec.effects_off)):
            names = self.strings(eff.get(key, []), ("effects", key), f"effects.{key}")
            target.extend((n, ("effects", key, i)) for i, n in enumerate(names))
        if "simulation" in data:
            spec.simulation = self.simulation(self.table(data["simulation"], ("simulation",), "[simulation]"))
        else:
            spec.simulation = None  # type: ignore[assignment]
        spec.outputs = self.outputs(self.table(data.get("outputs", {}), ("outputs",), "[outputs]"))
        if "sweep" in data:
            from ..sweeps.spec import from_table

            spec.sweep = from_table(data["sweep"], self.src)
        return spec


_KEY = r'(?:[A-Za-z0-9_-]+|"[^"]*"|\'[^\']*\')'


def _duplicate(text: str, line: int, msg: str) -> str:
    """tomllib's "Cannot overwrite a value" / "Cannot declare ('a',) twice", saying which key or table and
    where it was first given (tomllib names neither)."""
    lines = text.splitlines()
    here = lines[line - 1].strip() if line <= len(lines) else ""
    header = re.match(rf"^\[\s*({_KEY}(?:\s*\.\s*{_KEY})*)\s*\]", here)
    if header:
        name = re.sub(r"\s+", "", header.group(1))
        first = next((i for i, ln in enumerate(lines[:line - 1], 1)
                      if re.sub(r"\s+", "", ln.strip().split("#")[0]) == f"[{name}]"), None)
        where = f" (first at line {first})" if first else ""
        return f"the table [{name}] is declared twice{where}; merge the two into one"
    key = re.match(rf"^({_KEY}(?:\s*\.\s*{_KEY})*)\s*=", here)
    if not key:
        return msg
    name = re.sub(r"\s+", "", key.group(1))
    bare = name.strip("\"'")
    table = ""
    first = None
    for i in range(line - 2, -1, -1):  # back to the table this line is in
        ln = lines[i].strip()
        if re.match(r"^\[", ln):
            table = f" in {ln.split('#')[0].strip()}"
            break
        if first is None and re.match(rf"^(\"|')?{re.escape(bare)}(\"|')?\s*[=.]", ln):
            first = i + 1
    where = f" (first at line {first})" if first else ""
    return f"the key {bare!r} is given twice{table}{where}; keep one"


def parse_scene(text: str, file: str = "<scene>", default_name: str = "scene") -> SceneSpec:
    """Parse and shape-check scene text; ``file`` names it in errors."""
    with collector_paused():  # (tomllib's tables and the checked specifications: many small objects)
        return _parse_scene(text, file, default_name)


def _parse_scene(text: str, file: str, default_name: str) -> SceneSpec:
    data = _toml(text, file)
    src = Source(file, LineMap(text))
    return _Reader(src).scene(data, default_name)


def _toml(text: str, file: str) -> dict[str, Any]:
    """``tomllib.loads(text)``, its error a SceneError at the line, with a hint."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        line = None
        m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        if m:
            line = int(m.group(1))
            msg = msg[:m.start()].strip() + f" (column {m.group(2)})"
        elif "end of document" in msg:
            line = text.count("\n") + 1
        hint = ""
        src_line = text.splitlines()[line - 1] if line and line <= len(text.splitlines()) else ""
        unquoted = re.search(r"=\s*([-+]?[\d.]+(?:[eE][-+]?\d+)?\s+[A-Za-z][^,}\]#]*)", src_line)
        if msg.startswith(("Cannot overwrite a value", "Cannot declare")) and line:
            msg = _duplicate(text, line, msg)
        elif unquoted:
            hint = f"; a value with units is a string: write \"{unquoted.group(1).strip()}\" in quotes"
        elif msg.startswith("Unclosed"):
            hint = "; a bracket or brace opened on this line or above is not closed"
        raise SceneError(file, line, f"malformed TOML: {msg}{hint}") from None


def read_scene(path: str | FsPath) -> SceneSpec:
    """Read and shape-check the scene file at ``path``."""
    p = FsPath(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SceneError(str(path), None, "no such scene file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(str(path), None, f"cannot read the scene file: {exc}") from None
    return parse_scene(text, str(path), p.stem)
