"""The fault and bad-input campaign: shipped example scenes mutated as a new user would get them wrong, then run
through ``bondflow check`` and ``bondflow run --t-end`` (a short horizon), in-process.

:func:`mutate` draws (from a hypothesis ``data`` object) a shipped scene and one to three mutations:

structured, on the parsed table (then written back by :func:`dumps`, a small TOML writer):
  ``delete`` a key or a table; ``retype`` a value (number, string, boolean, list, table of the wrong kind);
  ``rename`` a key or a table (a typo: a letter dropped, doubled or in the other case, a suffix, or another
  key of the scene); ``range`` a number or a quantity out of range (zero, negative, 1e300, 1e-300);
  ``nonfinite`` (inf, -inf, nan, "inf V", "nan s"); ``unit`` a quantity with the wrong unit, an unknown unit,
  no unit, or a number given units; ``dangling`` a bond, signal or node port removed; ``doubled`` a bond,
  signal or node port given twice; ``rewire`` an end of a connection to another port, a missing one, a
  junction, itself, or the direction reversed; ``type`` a component of another registered type or a typo;
  ``effect`` an unknown, foreign or duplicated effect, for a component or the scene; ``output`` an unknown
  name, a malformed or non-finite expression, a stated unit that is wrong; ``setting`` a simulation option
  with an odd value (max_step, h0, rtol, atol, points, interval, times, max_order, index2, linear_solver,
  initialize, max_steps);

textual, on the written text: ``line`` a line deleted, ``dupline`` a line duplicated (a key or table given
twice), ``char`` a character inserted, ``truncate`` the file cut short, ``swap`` two lines swapped.

:func:`try_scene` runs the commands and classifies the outcome; :func:`check_outcome` asserts what the
issue asks: exit 0, 1 (failed, with a message) or 2 (rejected, with a message naming the file and a line or a
component), never 3; no traceback, no "internal error", no RuntimeWarning; and ``check --t-end`` refusing
exactly what ``run --t-end`` refuses, in the same words.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import re
import signal
import shutil
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
SEEDS = sorted([*ROOT.glob("examples/**/*.toml"), *ROOT.glob("plugins/*/examples/**/*.toml")])
#: each command may take this long [s] before the campaign calls it a hang (and fails)
HANG_S = 60
#: the run's step limit, written into every mutated scene that has a [simulation] table (a short horizon of
#: a scene mutated to be stiff must still end): a limit reached is a failed run, exit 1
MAX_STEPS = 3000
#: the horizon of ``run --t-end``: this share of the seed's end time
HORIZON = 1 / 50

STRUCTURED = ("delete", "retype", "rename", "range", "nonfinite", "unit", "dangling", "doubled", "rewire", "type",
              "effect", "output", "setting")
TEXTUAL = ("line", "dupline", "char", "truncate", "swap")
UNITS = ("kg", "m", "s", "V", "A", "ohm", "F", "H", "N", "Pa", "K", "rad/s", "N*m", "m**3/s", "Hz", "furlong", "degC",
         "volts", "kilo ohm", "%", "1/s", "m^2", "dB",
         "kohm", "uF", "ms", "")
ODD_VALUES: tuple[Any, ...] = (0, 1, -1, 2.5, -1e-300, 1e300, "abc", "", "1 kg", True, False, [], {}, ["x"],
                               {"a": 1}, math.inf, math.nan)
SETTINGS: dict[str, tuple[Any, ...]] = {
    "max_step": ("0 s", "-1 ms", "1e-9 s", "inf s", 0, "5 kg", "10 ms"),
    "h0": ("0 s", "1e-300 s", "1 us", "nan s", -1.0),
    "rtol": (0, -1e-6, 1e-20, 1.0, 2.0, math.nan, "1e-6", 1e-3),
    "atol": (0, -1.0, math.inf, 1e-300, "1e-8", 1e-3),
    "points": (0, 1, 2, -5, 10**9, 2.5, "10", 50),
    "interval": ("0 s", "-1 ms", "1e-15 s", "1 kg", 0.001, "nan s"),
    "times": ([], ["1 ms", "0 ms"], ["1 kg"], [1e400], ["1e9 s"], ["1 ms", "2 ms"]),
    "max_order": (0, 6, 2.5, "2", 1),
    "index2": ("drop", 1, "scale"),
    "linear_solver": ("lu", "", "sparse", "dense"),
    "initialize": ("yes", 0, False),
    "max_steps": (0, -1, 1.5, 10),
    "t_end": (0, -1, "1e400 s", math.inf, math.nan, "5 V", "1 min", ""),
}
EXPRESSIONS = ("1/0", "log(-1)", "x.y.z", "((", "sqrt(-1)", "1e400", "t**t**t", "foo(1)", "", "1 +", "t/0",
               "Max(t, 1/0)", "exp(1000*t)")


# ----- TOML -------------------------------------------------------------------------------------------
def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }" if v else "{}"
    return json.dumps(str(v))


def dumps(d: dict[str, Any]) -> str:
    """TOML text of a table of tables (what tomllib reads back as ``d``): the tables as ``[name]`` sections, what
    is inside them as inline tables, arrays one element a line where they are of strings."""
    lines = [f"{_key(k)} = {_value(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if isinstance(v, dict):
            lines.append(f"\n[{_key(k)}]")
            for kk, vv in v.items():
                if isinstance(vv, list) and vv and all(isinstance(x, str) for x in vv):
                    lines.append(f"{_key(kk)} = [\n" + "".join(f"    {_value(x)},\n" for x in vv) + "]")
                else:
                    lines.append(f"{_key(kk)} = {_value(vv)}")
    return "\n".join(lines) + "\n"


# ----- paths into the parsed scene ---------------------------------------------------------------------
def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append(prefix + (k,))
            out += _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append(prefix + (i,))
            out += _paths(v, prefix + (i,))
    return out


def _get(d: Any, path: tuple) -> Any:
    for p in path:
        d = d[p]
    return d


def _set(d: Any, path: tuple, value: Any) -> None:
    _get(d, path[:-1])[path[-1]] = value


def _delete(d: Any, path: tuple) -> None:
    parent = _get(d, path[:-1])
    del parent[path[-1]]


def _bodies(d: dict) -> list[tuple]:
    """Paths of the tables that hold components and connections: the scene and each word model."""
    out = [()]
    for name, m in (d.get("models") or {}).items() if isinstance(d.get("models"), dict) else []:
        if isinstance(m, dict):
            out.append(("models", name))
    return out


def _components(d: dict) -> list[tuple]:
    out = []
    for b in _bodies(d):
        comps = _get(d, b).get("components") if isinstance(_get(d, b), dict) else None
        if isinstance(comps, dict):
            out += [b + ("components", k) for k, v in comps.items() if isinstance(v, dict)]
    return out


def _connection_lists(d: dict) -> list[tuple]:
    out = []
    for b in _bodies(d):
        conns = _get(d, b).get("connections") if isinstance(_get(d, b), dict) else None
        if isinstance(conns, dict):
            for key in ("bonds", "signals"):
                if isinstance(conns.get(key), list) and conns[key]:
                    out.append(b + ("connections", key))
            if isinstance(conns.get("nodes"), dict):
                for n, ports in conns["nodes"].items():
                    if isinstance(ports, list) and ports:
                        out.append(b + ("connections", "nodes", n))
                    elif isinstance(ports, dict) and isinstance(ports.get("ports"), list) and ports["ports"]:
                        out.append(b + ("connections", "nodes", n, "ports"))
    return out


def _ports_of(d: dict) -> list[str]:
    """Every connection end the scene writes (to rewire into)."""
    ends = []
    for p in _connection_lists(d):
        for x in _get(d, p):
            if isinstance(x, str):
                ends += [e.strip() for e in x.split("->")]
    return ends


# ----- mutations -----------------------------------------------------------------------------------------
def _typo(draw, name: str) -> str:
    how = draw(range(5))
    if how == 0 and len(name) > 1:
        i = draw(range(len(name)))
        return name[:i] + name[i + 1:]
    if how == 1:
        i = draw(range(len(name)))
        return name[:i] + name[i] + name[i:]
    if how == 2:
        return name.swapcase() if name.swapcase() != name else name + "x"
    if how == 3:
        return name + draw(("_x", "2", "s", " "))
    return draw(("type", "effects", "domain", "R", "C", "I", "t_end", "record", "bonds", "nodes", "q", "x", "m"))


def _quantity(draw, v: Any, kind: str) -> Any:
    """A number or quantity string made out of range, non-finite or of the wrong unit."""
    number, unit = None, ""
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        number = float(v)
    elif isinstance(v, str):
        m = re.match(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*)$", v)
        if m:
            number, unit = float(m.group(1)), m.group(2)
    if number is None:
        number = 1.0
    if kind == "range":
        new = draw((0.0, -abs(number) or -1.0, number * 1e300 or 1e300, number * 1e-300 or 1e-300, -0.0))
    elif kind == "nonfinite":
        new = draw((math.inf, -math.inf, math.nan))
        if unit and draw((True, False)):
            return f"{'nan' if math.isnan(new) else ('inf' if new > 0 else '-inf')} {unit}"
        return new
    else:  # unit
        u = draw(UNITS)
        return f"{number:g} {u}".strip() if u or draw((True, False)) else f"{number:g}"
    return f"{new:g} {unit}".strip() if unit else new


def _leaves(d: dict) -> list[tuple]:
    return [p for p in _paths(d) if not isinstance(_get(d, p), (dict, list))]


def structured(draw, d: dict, op: str, types: list[str]) -> None:
    """Apply one structured mutation ``op`` to the parsed scene ``d`` in place (a no-op where it has no target)."""
    if op == "delete":
        paths = _paths(d)
        if paths:
            _delete(d, draw(paths))
    elif op == "retype":
        leaves = _leaves(d)
        if leaves:
            _set(d, draw(leaves), draw(ODD_VALUES))
    elif op == "rename":
        paths = [p for p in _paths(d) if isinstance(p[-1], str)]
        if paths:
            p = draw(paths)
            parent = _get(d, p[:-1])
            new = _typo(draw, p[-1])
            items = list(parent.items())
            parent.clear()
            for k, v in items:  # (in place, keeping the order; a name that exists already is overwritten)
                parent[new if k == p[-1] else k] = v
    elif op in ("range", "nonfinite", "unit"):
        leaves = [p for p in _leaves(d) if isinstance(_get(d, p), (int, float, str)) and not isinstance(_get(d, p), bool)
                  and p[-1] not in ("type", "name", "description")]
        numeric = [p for p in leaves if not isinstance(_get(d, p), str) or re.match(r"^\s*[-+.\d]", _get(d, p))]
        if numeric:
            p = draw(numeric)
            _set(d, p, _quantity(draw, _get(d, p), op))
    elif op in ("dangling", "doubled", "rewire"):
        lists = _connection_lists(d)
        if not lists:
            return
        lp = draw(lists)
        items = _get(d, lp)
        i = draw(range(len(items)))
        if op == "dangling":
            del items[i]
        elif op == "doubled":
            items.insert(draw(range(len(items) + 1)), items[i])
        else:
            x = items[i]
            ends = _ports_of(d) + ["ghost.port", "ghost", "loop", "src.p", "a.b.c.d"]
            if isinstance(x, str) and "->" in x:
                a, b = [e.strip() for e in x.split("->", 1)]
                how = draw(range(4))
                items[i] = (f"{b} -> {a}" if how == 0 else f"{a} -> {a}" if how == 1 else
                            f"{draw(ends)} -> {b}" if how == 2 else f"{a} -> {draw(ends)}")
            else:
                items[i] = draw(ends)
    elif op == "type":
        comps = _components(d)
        if comps:
            c = _get(d, draw(comps))
            c["type"] = draw(types) if draw((True, False)) else _typo(draw, str(c.get("type", "R")))
    elif op == "effect":
        comps = _components(d)
        effects = ("gravity", "friction", "flexible", "damping", "leakage", "compliance", "inertia", "bogus",
                   "geometric_stiffening", "stiff", "impact", "reverse")
        if comps and draw((True, False)):
            c = _get(d, draw(comps))
            c["effects"] = draw(([draw(effects)], {"on": [draw(effects)]}, {"off": [draw(effects)]},
                                 [draw(effects), draw(effects)], "gravity", {"on": "x"}, {"maybe": []}))
        else:
            d["effects"] = draw(({"on": [draw(effects)]}, {"off": [draw(effects)]}, {"on": [], "of": []}, [], "x"))
    elif op == "output":
        out = d.setdefault("outputs", {}) if isinstance(d.get("outputs", {}), dict) else {}
        how = draw(range(4))
        if how == 0:
            out["record"] = [*(out.get("record") or [] if isinstance(out.get("record"), list) else []),
                             draw(("ghost.q", "c.port", "t", "", "r.port.x", "mass.p"))]
        elif how == 1:
            ex = out.get("expressions") if isinstance(out.get("expressions"), dict) else {}
            ex[draw(("e1", "t", "1bad", "P"))] = draw(EXPRESSIONS)
            out["expressions"] = ex
        elif how == 2:
            ex = out.get("expressions") if isinstance(out.get("expressions"), dict) else {}
            ex["e2"] = {"expr": draw(EXPRESSIONS[:3] + ("t",)), "unit": draw(UNITS)}
            out["expressions"] = ex
        else:
            out["plot"] = draw((["x"], [["ghost"]], "yes", [[]], False))
    elif op == "setting":
        sim = d.get("simulation")
        if isinstance(sim, dict):
            key = draw(sorted(SETTINGS))
            sim[key] = draw(SETTINGS[key])


def textual(draw, text: str, op: str) -> str:
    lines = text.split("\n")
    if op == "line" and lines:
        del lines[draw(range(len(lines)))]
    elif op == "dupline" and lines:
        i = draw(range(len(lines)))
        lines.insert(i, lines[i])
    elif op == "char":
        i = draw(range(len(text) + 1))
        return text[:i] + draw(("[", "]", "{", "}", "=", '"', ",", "#", "\\", "\x00", "é", "\t")) + text[i:]
    elif op == "truncate":
        return text[:draw(range(len(text) + 1))]
    elif op == "swap" and len(lines) > 1:
        i, j = draw(range(len(lines))), draw(range(len(lines)))
        lines[i], lines[j] = lines[j], lines[i]
    return "\n".join(lines)


def _limit(d: dict) -> None:
    """The campaign's step limit (a short horizon must end even for a scene mutated to be stiff)."""
    sim = d.get("simulation")
    if isinstance(sim, dict):
        ms = sim.get("max_steps")
        if "max_steps" not in sim or (isinstance(ms, int) and not isinstance(ms, bool) and ms > MAX_STEPS):
            sim["max_steps"] = MAX_STEPS  # (a value mutated to another kind is left: that is the mutation)


@dataclass
class Mutant:
    seed: Path
    ops: list[str]
    text: str


def mutate(draw, types: list[str]) -> Mutant:
    """A shipped scene with one to three mutations (``draw(options)`` picks one of a sequence or range)."""
    seed = draw(SEEDS)
    d = tomllib.loads(seed.read_text(encoding="utf-8"))
    ops = [draw(STRUCTURED + TEXTUAL) for _ in range(draw((1, 1, 1, 2, 2, 3)))]  # (mostly one: more get past)
    for op in (o for o in ops if o in STRUCTURED):
        structured(draw, d, op, types)
    _limit(d)
    text = dumps(d)
    for op in (o for o in ops if o in TEXTUAL):
        text = textual(draw, text, op)
    return Mutant(seed, ops, text)


# ----- running ------------------------------------------------------------------------------------------
class Hang(BaseException):
    """A command that took longer than HANG_S (BaseException: no handler of bondflow catches it)."""


@contextlib.contextmanager
def _time_limit(seconds: float):
    def alarm(signum, frame):
        raise Hang(f"no answer after {seconds} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@dataclass
class Outcome:
    code: int
    out: str
    err: str
    warnings: list[str] = field(default_factory=list)


def command(argv: list[str]) -> Outcome:
    from bondflow.cli import main

    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), _time_limit(HANG_S):
            code = main(argv)
    shown = [f"{w.category.__name__}: {w.message}" for w in caught if issubclass(w.category, (RuntimeWarning,
                                                                                              UserWarning))]
    return Outcome(int(code), out.getvalue(), err.getvalue(), shown)


@dataclass
class Tried:
    mutant: Mutant
    path: Path
    check: Outcome
    check_t: Outcome
    run: Outcome
    horizon: float
    #: recorded columns of a run that ended with exit 0 holding values that are not finite
    nonfinite: list[str] = field(default_factory=list)

    @property
    def kind(self) -> str:
        """The outcome class: "rejected by check" (2), "ran: success or stopped" (0), "ran: failed" (1)."""
        return {2: "rejected (exit 2)", 0: "ran to the horizon (exit 0)", 1: "simulation failed (exit 1)"}.get(
            self.run.code, f"exit {self.run.code}")

    @property
    def reason(self) -> str:
        """What an exit-2 message is about (for the report's breakdown)."""
        e = self.run.err if self.run.code == 2 else self.check.err
        for key, pattern in REASONS:
            if re.search(pattern, e):
                return key
        return "other"


REASONS = (("malformed TOML", r"malformed TOML"), ("unknown key or table", r"unknown key"),
           ("missing type, component or argument", r"has no 'type'|has no components|missing '|takes no argument"),
           ("unknown component type", r"unknown component type"), ("unknown parameter", r"unknown parameter|has no parameter"),
           ("a law's names or form", r"the law .* uses|cannot read law|its equations"),
           ("value out of range", r"is out of range"), ("value not finite", r"not a finite|must be a finite"),
           ("wrong units", r"expected units|cannot read .* as a quantity|not a unit pint"),
           ("connection", r"dangling port|bonded twice|linked twice|no port|no component or port|is a junction|"
                          r"is a component, not a port|signal port|is a word-model instance|expected \"FROM -> TO\"|"
                          r"not a dotted path|node |cannot connect|signal input|domain|has no bonds"),
           ("structurally singular or index > 2", r"structurally singular|index above two"),
           ("singular or not finite at the start", r"singular at the start|not finite at the start"),
           ("effects", r"effect"), ("outputs", r"record|expression|plot"),
           ("simulation settings", r"t_end|rtol|atol|max_step|h0|points|interval|times|max_order|index2|"
                                   r"linear_solver|initialize|max_steps|\[simulation\]"),
           ("wrong kind of value", r"must be|expected a"))


def try_scene(m: Mutant, workdir: Path, k: int) -> Tried:
    path = workdir / f"s{k}.toml"
    path.write_text(m.text, encoding="utf-8")
    import bondflow.scenes as scenes

    horizon = scenes.loads(m.seed.read_text(encoding="utf-8"), file=str(m.seed)).settings()["t_end"] * HORIZON
    t = repr(horizon)
    out = workdir / f"o{k}"
    tried = Tried(m, path, command(["check", str(path)]), command(["check", str(path), "--t-end", t]),
                  command(["run", str(path), "--t-end", t, "-o", str(out), "--no-plot", "-q"]), horizon)
    if tried.run.code == 0:
        import numpy as np

        npz = next(out.glob("*.npz"), None)
        if npz is not None:
            z = np.load(npz)
            tried.nonfinite = [str(n) for n in z["names"] if not np.isfinite(z[str(n)]).all()]
    shutil.rmtree(out, ignore_errors=True)
    path.unlink()
    return tried


def _names_something(err: str, text: str) -> bool:
    """An exit-2 message without a line still names what is wrong: a component, key or value of the scene (in
    quotes), a table (in brackets, also one that is missing), or the option ``--t-end``."""
    words = set(re.findall(r"[A-Za-z_][\w.]*", text))
    quoted = re.findall(r"'([^']+)'", err)
    return any(q in words or q in text for q in quoted) or re.search(r"\[\w+\]", err) is not None \
        or "--t-end" in err


def check_outcome(t: Tried) -> None:
    """The campaign's assertions on one scene (see the module docstring)."""
    for name, o in (("check", t.check), ("check --t-end", t.check_t), ("run --t-end", t.run)):
        where = f"{name} of a mutant of {t.mutant.seed.name} ({', '.join(t.mutant.ops)}):\n{t.mutant.text}\n{o.err}"
        assert o.code in (0, 1, 2), where
        assert "Traceback" not in o.err and "internal error" not in o.err, where
        assert not o.warnings, (o.warnings, where)
        if o.code == 2:
            first = o.err.splitlines()[0] if o.err else ""
            assert first.startswith(f"error: {t.path}"), where
            has_line = re.match(rf"error: {re.escape(str(t.path))}:\d+: ", first) is not None
            assert has_line or _names_something(first, t.mutant.text), where
        if o.code == 1:
            assert o.err.startswith(("error: simulation failed: ", "error: the outputs could not")), where
        if o.code == 0 and name != "run --t-end":
            assert o.out.startswith("ok: "), where
    assert (t.check_t.code == 2) == (t.run.code == 2), ("check --t-end and run --t-end disagree", t.check_t.err,
                                                        t.run.err, t.mutant.text)
    if t.run.code == 2:
        assert t.check_t.err == t.run.err, (t.check_t.err, t.run.err)


@dataclass
class Tally:
    tried: int = 0
    by_class: dict[str, int] = field(default_factory=dict)
    by_reason: dict[str, int] = field(default_factory=dict)
    by_op: dict[str, int] = field(default_factory=dict)
    by_seed: dict[str, int] = field(default_factory=dict)
    with_line: int = 0
    check_only: int = 0
    internal_errors: int = 0
    nonfinite_runs: int = 0

    def add(self, t: Tried) -> None:
        self.tried += 1
        self.by_class[t.kind] = self.by_class.get(t.kind, 0) + 1
        if t.run.code == 2:
            self.by_reason[t.reason] = self.by_reason.get(t.reason, 0) + 1
            self.with_line += re.match(rf"error: {re.escape(str(t.path))}:\d+: ", t.run.err) is not None
        elif t.check.code == 2:  # (refused by plain check, but not on the run's horizon: a bad t_end, say)
            self.check_only += 1
        for op in t.mutant.ops:
            self.by_op[op] = self.by_op.get(op, 0) + 1
        seed = str(t.mutant.seed.relative_to(ROOT))
        self.by_seed[seed] = self.by_seed.get(seed, 0) + 1
        self.internal_errors += any(o.code == 3 for o in (t.check, t.check_t, t.run))
        self.nonfinite_runs += bool(t.nonfinite)

    def as_dict(self) -> dict[str, Any]:
        return {"scenes": self.tried, "by_class": self.by_class, "by_reason": dict(sorted(self.by_reason.items())),
                "rejections_with_a_line": self.with_line,
                "refused_by_check_only_without_the_horizon": self.check_only, "internal_errors": self.internal_errors,
                "successful_runs_with_values_not_finite": self.nonfinite_runs,
                "by_mutation": dict(sorted(self.by_op.items())), "by_seed": dict(sorted(self.by_seed.items()))}
