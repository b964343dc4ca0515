"""bondflow-joint: planar rigid bodies, joints, springs and applied loads.

Velocity formulation (BondSim): every planar port carries efforts (Fx, Fy, M)
[N, N, N m], the force and moment *on the component* at that point, and
flows (vx, vy, w) [m/s, m/s, rad/s], the velocity of that point, all in the
global frame. Positions and angles are integrals of velocities, so joints are
velocity relations and closed loops give index-2 DAEs; the drift of the
position-level constraints is reported by :func:`bondflow_joint.drift.joint_drift`.

Ports of different components that meet at one point are joined by
``model.node(p, q, ...)`` (a planar 1-junction: common velocity, forces sum to
zero); :func:`pin` and :func:`weld` do that for joints.
"""

from .components import Body, Ground, PointMass
from .joints import Prismatic, Revolute, Weld
from .forces import Force, SpringDamper, Torque
from .sources import FreeEnd, PrescribedAngle, PrescribedMotion
from .assembly import ground_pin, pin, pins, weld
from .drift import joint_drift, port_position
from .energy import energy_balance, energy_terms

__all__ = ["Body", "Ground", "PointMass", "Revolute", "Prismatic", "Weld", "Force", "SpringDamper", "Torque",
           "PrescribedMotion", "PrescribedAngle", "FreeEnd",
           "pin", "weld", "ground_pin", "pins", "joint_drift", "port_position", "energy_terms",
           "energy_balance"]
