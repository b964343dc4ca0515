"""Word models: components made of components and bonds, with exposed ports.

A word model is a :class:`Model`; subclass it to define one type that is
reused many times::

    class RCStage(Model):
        def __init__(self, name=None, /, R=1.0, C=1.0):
            super().__init__(name)
            node = self.add("node", Zero())
            series = self.add("series", One())
            self.add("r", elements.R(R=R))
            self.add("c", elements.C(C=C))
            self.expose("inlet", series)      # a new bond position of the 1-junction
            self.connect(series, self.r.port)
            self.connect(series, node)
            self.connect(node, self.c.port)
            self.expose("outlet", node)

``connect(a, b)`` joins two power ports by a bond whose power points from a
to b, or a signal output a to a signal input b. A junction given instead of a
port gets a new bond position. Models nest to any depth; every component,
port, parameter and variable has a dotted path from the root
(``stage3.c.q``).
"""

from __future__ import annotations

from typing import Any
from collections.abc import Iterator

from .components import Component, ModelError, did_you_mean, tree_path
from .junctions import Junction
from .ports import PortRef, Power, get_domain


def _is_flange(ref: PortRef) -> bool:
    """A pin/flange port of a domain whose points are 1-junctions (mechanics)."""
    while isinstance(ref.owner, Model):
        ref = ref.owner.exposed[ref.name]
    spec = ref.spec
    if not getattr(spec, "pin", False) or spec.domain is None:
        return False
    return get_domain(spec.domain).node == "1"


def _resolved_domain(ref: PortRef) -> str | None:
    while isinstance(ref.owner, Model):
        ref = ref.owner.exposed[ref.name]
    return getattr(ref.spec, "domain", None)


class Model:
    """A word model: children by name, connections, exposed ports."""

    def __init__(self, name: str | None = None, /):
        self.name = name
        self.parent: Model | None = None
        self.children: dict[str, Component | Model] = {}
        # the connections as one flat list of both ends' owner, port name and port spec (the owner
        # may be a word model, whose exposed port flattening resolves): no objects per bond (a
        # 10,000-stage model makes 40,000 bonds, and the cyclic garbage collector's passes over
        # objects made per bond cost more than making them)
        self._ends: list[Any] = []  # per connection: from-owner, name, spec, to-owner, name, spec
        self._links: list[int] = []  # which connections are signal links (the rest are bonds)
        self.exposed: dict[str, PortRef] = {}

    # ----- building -------------------------------------------------------------------------
    def add(self, name: str, child: Component | Model) -> Any:
        """Add ``child`` under ``name`` and return it."""
        children = self.children
        if type(name) is not str or not name.isidentifier() or name in children \
                or not isinstance(child, (Component, Model)) or child.parent is not None:
            self._refuse(name, child)
        child.name = name
        child.parent = self
        children[name] = child
        return child

    def _refuse(self, name: Any, child: Any) -> None:
        """The error for a child that :meth:`add` cannot take."""
        if not isinstance(name, str) or not name.isidentifier():
            raise ModelError(f"{self._where()}: child name {name!r} must be an identifier")
        if name in self.children:
            raise ModelError(f"{self._where()}: there is already a child named {name!r}")
        if not isinstance(child, (Component, Model)):
            raise ModelError(f"{self._where()}: {name!r} must be a component or a model, got {child!r}")
        raise ModelError(f"{self._where()}: {child!r} already belongs to {child.parent!r}")

    def _port(self, x: Any, role: str) -> PortRef:
        if isinstance(x, Junction):
            return x.new_port()
        if isinstance(x, PortRef):
            return x
        raise ModelError(f"{self._where()}: connect() {role} must be a port or a junction, got {x!r}")

    def connect(self, a: Any, b: Any) -> None:
        """Bond a to b (power from a to b), or link signal output a to signal input b."""
        # the common cases first (this runs once per bond of a large model); both ends are resolved
        # inline: a helper called for each end costs 0.45 us a bond, 8 % of a 10,000-stage build
        if type(a) is PortRef:
            oa, na, sa = a.owner, a.name, a._spec or a.spec
        elif isinstance(a, Junction):
            sa = a.add_bond_position()
            oa, na = a, sa.name
        else:
            pa = self._port(a, "first argument")
            oa, na, sa = pa.owner, pa.name, pa.spec
        if type(b) is PortRef:
            ob, nb, sb = b.owner, b.name, b._spec or b.spec
        elif isinstance(b, Junction):
            sb = b.add_bond_position()
            ob, nb = b, sb.name
        else:
            pb = self._port(b, "second argument")
            ob, nb, sb = pb.owner, pb.name, pb.spec
        if not (type(sa) is Power and type(sb) is Power and not (sa.pin and sb.pin)
                and type(oa) is not Model and type(ob) is not Model):
            pa, pb = PortRef(oa, na, sa), PortRef(ob, nb, sb)
            ka, kb = sa.kind, sb.kind
            if ka != kb:
                raise ModelError(f"{self._where()}: cannot connect {ka} port {pa.path} to {kb} port {pb.path}")
            if ka == "signal":
                if sa.direction != "out" or sb.direction != "in":
                    raise ModelError(f"{self._where()}: a signal goes from an output to an input; "
                                     f"{pa.path} is an {sa.direction}put, {pb.path} an {sb.direction}put")
                self._links.append(len(self._ends) // 6)
            elif _is_flange(pa) and _is_flange(pb):
                # two flanges joined directly share their velocity: a node of two, not a bond
                self.node(pa, pb)
                return
        self._ends.extend((oa, na, sa, ob, nb, sb))

    @property
    def connections(self) -> list[tuple[PortRef, PortRef]]:
        """The bonds and signal links made here, as (from, to) port pairs, in the order made."""
        e = self._ends
        return [(PortRef(*e[k:k + 3]), PortRef(*e[k + 3:k + 6])) for k in range(0, len(e), 6)]

    def node(self, *ports: PortRef, name: str | None = None) -> Junction:
        """Join several power ports at one point: a 0-junction where the domain's effort is common
        (electrical, hydraulic), a 1-junction where its flow is (mechanics); bonds point into each port.
        Returns the junction, added to this model as ``name`` (default ``node<k>``)."""
        from .junctions import One, Zero

        if len(ports) < 2:
            raise ModelError(f"{self._where()}: node() joins two or more ports, got {len(ports)}")
        domains = {_resolved_domain(p) for p in ports} - {None}
        if len(domains) > 1:
            raise ModelError(f"{self._where()}: node() of ports of different domains "
                             f"{sorted(domains)}: {', '.join(p.path for p in ports)}")
        if not domains:
            raise ModelError(f"{self._where()}: node() cannot tell the domain of {', '.join(p.path for p in ports)}")
        from .ports import get_domain

        dom = get_domain(domains.pop())
        junction = (Zero if dom.node == "0" else One)(domain=dom.name)
        k = len(self.children)
        while name is None or name in self.children:
            name, k = f"node{k}", k + 1
        self.add(name, junction)
        for p in ports:
            self.connect(junction, p)
        return junction

    def expose(self, name: str, inner: Any) -> PortRef:
        """Make ``inner`` (a port of a child, or a junction) a port ``name`` of this model."""
        if name in self.exposed or name in self.children:
            raise ModelError(f"{self._where()}: the name {name!r} is taken")
        self.exposed[name] = self._port(inner, "exposed port")
        return PortRef(self, name)  # type: ignore[arg-type]

    # ----- looking up -----------------------------------------------------------------------
    def port_spec(self, name: str):
        try:
            return self.exposed[name].spec
        except KeyError:
            raise ModelError(f"{self._where()}: no port {name!r}{did_you_mean(name, self.exposed)}; "
                             f"exposed ports are {sorted(self.exposed)}") from None

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_") or name in ("children", "exposed", "parent", "name"):
            raise AttributeError(name)
        if name in self.children:
            return self.children[name]
        if name in self.exposed:
            return PortRef(self, name)  # type: ignore[arg-type]
        raise AttributeError(f"{self._where()} has no child or port {name!r}"
                             f"{did_you_mean(name, [*self.children, *self.exposed])}")

    def __getitem__(self, path: str) -> Any:
        """The child, port or nested child at a dotted path (``"motor.armature"``)."""
        node: Any = self
        for part in path.split("."):
            if isinstance(node, Model) and part in node.children:
                node = node.children[part]
            elif isinstance(node, Model) and part in node.exposed:
                node = PortRef(node, part)  # type: ignore[arg-type]
            elif isinstance(node, Component) and not isinstance(node, Junction) and \
                    part in {p.name for p in node.port_specs()}:
                node = PortRef(node, part)
            else:
                options = list(node.children) if isinstance(node, Model) else []
                raise KeyError(f"no {part!r} in {getattr(node, 'path', '') or 'the model'} (path {path!r})"
                               f"{did_you_mean(part, options)}")
        return node

    @property
    def path(self) -> str:
        return tree_path(self)

    def _where(self) -> str:
        return f"model {self.path or self.name or type(self).__name__}"

    def walk(self) -> Iterator[tuple[Model, Component]]:
        """Every leaf component below, with the model that holds it (depth first)."""
        for child in self.children.values():
            if isinstance(child, Model):
                yield from child.walk()
            else:
                yield self, child

    def models(self) -> Iterator[Model]:
        yield self
        for child in self.children.values():
            if isinstance(child, Model):
                yield from child.models()

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.path or self.name or ''}>"

    def compile(self, **options: Any):
        """Compile this model (as the root) into a DAE; see :func:`bondflow.compile.compile_model`."""
        from .compile import compile_model

        return compile_model(self, **options)
