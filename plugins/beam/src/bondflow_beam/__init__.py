"""bondflow-beam: co-rotational planar beam elements for large rotations, meshed beams, rigid-or-flexible links.

The element (:class:`BeamElement`) has the planar ports of bondflow-joint at its two nodes, so beams
join bodies and joints directly; :class:`Beam` meshes itself into n elements; :class:`Link` is a
slender link that is a rigid body or, with the effect ``flexible``, a meshed beam.
"""

from .components import Beam, BeamElement, Link
from .modal import natural_frequencies

__all__ = ["Beam", "BeamElement", "Link", "natural_frequencies"]
