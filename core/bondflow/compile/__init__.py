"""The compiler: a model tree to one DAE F(t, y, y') = 0, in six passes.

1. **flatten** (:func:`.flatten.flatten`): the tree to a :class:`~.flatten.Flat`: leaf components,
   bonds and signal links, the domain of every port.
2. **aliases** (:func:`.aliases.join_aliases`): the bond variables joined by junction equalities and
   two-term balances in a signed union-find, one unknown per class (:class:`~.aliases.PortUnknowns`).
3. **kernels** (:func:`.groups.group_kernels`): the leaves grouped by type, each type's residuals and
   partial derivatives derived once (:mod:`.kernels`) and evaluated over all its instances through index
   arrays; parameters, modes and initial values (:class:`~.groups.Groups`).
4. **assembly** (:func:`.assemble.assemble`): the groups and the junction rows left as one
   :class:`CompiledDAE`, with its names.
5. **structure and index** (:func:`.structure.classify`): variables and equations classified
   (differential, algebraic, index 2); a singular system or one of index above two is reported with
   the components named.
6. **elimination** (:func:`.eliminate.choose_elimination`): where it reduces the work, the algebraic
   variables that one linear equation defines explicitly are substituted out (:mod:`.eliminate`).

The structure pass needs the incidence of every equation, which the kernels (each type's derived
equations) and the assembly (their index arrays and the junction rows) give, so it follows them.
"""

from __future__ import annotations

import time
from typing import Any

from ..collector import collector_paused
from ..components import Component
from ..models import Model
from .aliases import join_aliases
from .assemble import assemble
from .flatten import flatten
from .groups import group_kernels
from .structure import StructuralError, classify
from .system import CompiledDAE

__all__ = ["compile_model", "CompiledDAE", "StructuralError"]


def compile_model(root: Model | Component, *, eliminate: bool | str = "auto") -> Any:
    """Compile ``root`` (a :class:`~bondflow.models.Model`, or one component) into a DAE: a
    :class:`CompiledDAE`, or a :class:`~bondflow.compile.eliminate.ReducedDAE` where the algebraic
    variables that one linear equation defines explicitly (a resistor's effort, a capacitor's voltage, a
    junction balance's last flow) are substituted out.

    ``eliminate``: ``"auto"`` (the default) substitutes where it reduces the work (the rule:
    :func:`~bondflow.compile.eliminate.choose_elimination`; a model of at most 150 unknowns keeps them
    all); ``True`` wherever it can; ``False`` never. A reduced model's ``lookup`` covers the kept
    variables, ``value(name, y)`` and ``Results[name]`` every variable; its error test covers the kept
    unknowns. ``stats`` of the result says what was chosen and why, and how long each pass took [s].

    Raises :class:`ModelError` (dangling port, domain clash, bad parameter),
    :class:`~bondflow.units.UnitError`, or :class:`StructuralError` (singular,
    index above two) with the components named.
    """
    with collector_paused():
        times = _Times()
        flat = times("flatten", flatten, _as_model(root))
        ports = times("aliases", join_aliases, flat)
        groups = times("kernels", group_kernels, flat, ports)
        dae = times("assembly", assemble, flat, ports, groups)
        _release(flat, ports)
        times("structure", classify, dae)
        dae.stats["passes"] = times.passes
        from .eliminate import choose_elimination

        return times("elimination", choose_elimination, dae, eliminate)


class _Times:
    """Calls a pass and keeps its wall time [s] under its name (``passes``)."""

    def __init__(self) -> None:
        self.passes: dict[str, float] = {}

    def __call__(self, name: str, fn: Any, *args: Any) -> Any:
        t0 = time.perf_counter()
        out = fn(*args)
        self.passes[name] = time.perf_counter() - t0
        return out


def _release(flat: Any, ports: Any) -> None:
    """Drop what no pass needs after the assembly from the flattened model and the port unknowns (the
    model's names keep the rest: :class:`~.assemble.Naming`): 40 MiB at 100,000 RC cells."""
    flat.bond_tail, flat.bond_head, flat.pid_is_head = None, None, None
    flat.is_junction, flat.types, flat.signal_outputs, flat.junction_mask = [], [], [], None
    ports.kept = ports.kept_ids = ports.row_junction = ports.bond_size = ports.best = None


def _as_model(root: Model | Component) -> Model:
    """``root``, or a lone component wrapped in a model of its own."""
    if isinstance(root, Component):
        wrapper = Model("root")
        wrapper.add(root.name or type(root).__name__.lower(), root)
        return wrapper
    return root
