"""The text of ``bondflow describe``: what a scene compiles to.

Components with their types, providers and effects (active and on offer), the
plugins imported, variables by kind (differential, algebraic, index 2) with
units, and every equation grouped by the component it came from (through
:meth:`CompiledDAE.equation_owner`).
"""

from __future__ import annotations

import re
from collections import defaultdict

import numpy as np

from .. import plugins
from ..dae import KIND_NAMES
from ..junctions import Junction

EQ_KIND_NAMES = {0: "differential", 1: "algebraic", 2: "constraint"}


def _pretty(text: str, comp) -> str:
    """Kernel symbol names back to the component's names: ``port_e0`` -> ``port.e``, ``der_q`` -> ``q'``."""
    if comp is None:
        return text
    for spec in comp.port_specs():
        if spec.kind != "power":
            continue
        for letter in "ef":
            pat = re.compile(rf"\b{re.escape(spec.name)}_{letter}(\d+)\b")
            ks = {m.group(1) for m in pat.finditer(text)}
            scalar = ks <= {"0"}
            text = pat.sub(lambda m, name=spec.name, letter=letter, scalar=scalar:
                          f"{name}.{letter}" if scalar else f"{name}.{letter}[{m.group(1)}]", text)
    return re.sub(r"\bder_(\w+)", r"\1'", text)


def _names(dae, code: int, limit: int) -> tuple[int, str]:
    idx = np.flatnonzero(dae.kinds == code)
    shown = [f"{dae.names[i]} [{dae.units[i]}]" if dae.units[i] else dae.names[i] for i in idx[:limit]]
    more = f", ... ({len(idx) - limit} more)" if len(idx) > limit else ""
    return len(idx), (", ".join(shown) + more) if shown else "-"


def describe_scene(scene, limit: int = 400) -> str:
    """The description of a compiled scene (``scene.compile()`` must have run)."""
    dae, built, spec = scene.dae, scene.built, scene.spec
    lines = [f"scene {scene.name!r} ({scene.file})" + (f": {spec.description}" if spec.description else "")]
    providers = sorted(set(built.providers.values()))
    lines.append(f"plugins providing its components: {', '.join(providers) or '-'}")
    loaded = sorted(p.label for p in plugins.loaded_plugins())
    lines.append(f"plugins imported in this process: {', '.join(loaded) or '-'}")
    if built.word_models:
        lines.append("word models: "
                     + ", ".join(f"{k}" + (f" ({v})" if v else "") for k, v in built.word_models.items()))
    lines.append("")
    lines.append(f"components ({len(built.leaves)}):")
    width = max((len(p) for p in built.leaves), default=4)
    twidth = max((len(t) for t in built.types.values()), default=4)
    for path, comp in built.leaves.items():
        typ = built.types[path]
        if isinstance(comp, Junction):
            lines.append(f"  {path:<{width}}  {typ:<{twidth}}  junction")
            continue
        offered = sorted(getattr(comp, "effects", {}) or {})
        # (a registered word model, a four-bar's Link, keeps no active_effects: the scene's choice does)
        active = sorted(getattr(comp, "active_effects", None) or built.effects.get(path, ()))
        eff = ""
        if offered:
            off = [e for e in offered if e not in active]
            eff = f"effects on: {', '.join(active) or '-'}; off: {', '.join(off) or '-'}"
        lines.append(f"  {path:<{width}}  {typ:<{twidth}}  {built.providers.get(typ, '')}"
                     + (f"  {eff}" if eff else ""))
    lines.append("")
    lines.append(f"{dae.n} unknowns, {dae.n} equations, structural index {dae.index}")
    elimination = getattr(dae, "stats", {}).get("elimination")
    if elimination is not None:
        lines.append(f"elimination: {elimination['reason']}")
    for code, label in KIND_NAMES.items():
        n, text = _names(dae, code, limit)
        lines.append(f"{label} ({n}): {text}")
    lines.append("")
    lines.append("equations by component:")
    groups: dict[str, list[str]] = defaultdict(list)
    order: list[str] = []
    for r in range(min(dae.n, limit)):
        owner = dae.equation_owner(r)
        path, _, rest = owner.partition(" (")
        rest = rest[:-1] if rest.endswith(")") else rest
        typ_prefix = rest.split(": ", 1)
        if len(typ_prefix) == 2 and not rest.endswith("-junction balance"):
            rest = _pretty(typ_prefix[1], built.leaves.get(path))
        if path not in groups:
            order.append(path)
        kind = EQ_KIND_NAMES.get(int(dae.eq_kinds[r]), "?") if r < len(dae.eq_kinds) else "?"
        groups[path].append(f"    [{r}] {rest}  ({kind})")
    for path in order:
        typ = built.types.get(path, "")
        lines.append(f"  {path}" + (f" ({typ})" if typ else "") + ":")
        lines.extend(groups[path])
    if dae.n > limit:
        lines.append(f"  ... {dae.n - limit} more equations (use --limit)")
    return "\n".join(lines)
