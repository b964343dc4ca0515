"""The co-rotational planar beam element (Euler-Bernoulli, large rotations, small strains).

Kinematics (Crisfield, *Non-linear Finite Element Analysis of Solids and Structures*, vol. 1, ch. 7;
Le, Battini & Hjiaj, Comput. Mech. 2011, for the dynamics): the element's chord from node 1 to node
2 has current length l and direction (c, s) = (x2 - x1, y2 - y1)/l; the deformation is measured in
the frame that turns with the chord: the extension u = l - l0 and the end rotations relative to the
chord, theta_i = alpha_i - beta (alpha_i the node's absolute cross-section angle, beta the chord
angle), computed branch-free as atan2(sin(alpha_i) c - cos(alpha_i) s, cos(alpha_i) c + sin(alpha_i) s).

Strain energy: U = EA l0 eps^2 / 2 + (EI/l0)(2 t1^2 + 2 t1 t2 + 2 t2^2), with the mean axial strain
eps = u/l0, plus, with geometric stiffening, the shallow-arch term (1/l0) int w'^2/2 dx =
(2 t1^2 - t1 t2 + 2 t2^2)/30 of the cubic Hermite deflection (the coupling of the axial force with
bending that stiffens a rotating beam). Internal forces are grad U.

Inertia: the kinetic energy T = v_l^T M_l v_l / 2 of the local nodal velocities (the global nodal
velocities turned into the chord frame, and the node angular velocities) with the consistent mass of
the element: linear axial shape functions (rho A l0 / 6 [2 1; 1 2]) and cubic Hermite bending shape
functions (rho A l0 / 420 [...]), plus with the rotary-inertia effect the cross-section rotary
inertia (rho I / (30 l0) [...]) (Przemieniecki, *Theory of Matrix Structural Analysis*, 1968). The
equations of motion are Lagrange's for that T: d/dt(dT/dv) - dT/dq + grad U + damping = port forces,
so the element conserves T + U exactly in continuous time and is exact for rigid motions.

Damping (effect ``damping``): Kelvin-Voigt, stress proportional to strain rate with time constant
eta [s]: the Rayleigh function D = eta (EA l0 eps'^2/2 + (EI/l0)(2 t1'^2 + 2 t1' t2' + 2 t2'^2)),
forces dD/dv, dissipated power 2D (integrated in the state Ed).
"""

from __future__ import annotations

from functools import cache

import sympy

EFFECTS = {
    "geometric_stiffening": "axial force - bending coupling (shallow-arch strain term) inside each element",
    "rotary_inertia": "cross-section rotary inertia rho I",
    "damping": "Kelvin-Voigt structural damping with time constant eta",
    "gravity": "uniform gravity (gx, gy), the element's weight shared by its nodes",
}


def _sym(name: str) -> sympy.Symbol:
    return sympy.Symbol(name, real=True)


Q_NAMES = ("x1", "y1", "a1", "x2", "y2", "a2")
V_NAMES = ("u1", "v1", "w1", "u2", "v2", "w2")
P_NAMES = ("E", "A", "I", "rho", "l0", "eta", "gx", "gy")
#: internal variables of the element: chord length [m], direction cosines, end rotations [rad], axial force
#: [N], end moments [N m], local node velocities [m/s] (axial, transverse)
CHORD = ("l", "c", "s", "t1", "t2", "ul1", "wl1", "ul2", "wl2")


def consistent_mass(m, l, rhoI, rotary: bool) -> sympy.Matrix:
    """6x6 local consistent mass on (axial1, transverse1, rot1, axial2, transverse2, rot2)."""
    M = sympy.zeros(6, 6)
    ax = m / 6 * sympy.Matrix([[2, 1], [1, 2]])
    bend = m / 420 * sympy.Matrix([[156, 22 * l, 54, -13 * l], [22 * l, 4 * l**2, 13 * l, -3 * l**2],
                                   [54, 13 * l, 156, -22 * l], [-13 * l, -3 * l**2, -22 * l, 4 * l**2]])
    if rotary:
        bend += rhoI / (30 * l) * sympy.Matrix([[36, 3 * l, -36, 3 * l], [3 * l, 4 * l**2, -3 * l, -l**2],
                                                 [-36, -3 * l, 36, -3 * l], [3 * l, -l**2, -3 * l, 4 * l**2]])
    ia, ib = [0, 3], [1, 2, 4, 5]
    for r in range(2):
        for c in range(2):
            M[ia[r], ia[c]] = ax[r, c]
    for r in range(4):
        for c in range(4):
            M[ib[r], ib[c]] = bend[r, c]
    return M


def _rotate_to_global(c, s, y):
    """Global nodal vector of a local one (axial, transverse, moment) per node."""
    return [c * y[0] - s * y[1], s * y[0] + c * y[1], y[2], c * y[3] - s * y[4], s * y[3] + c * y[4], y[5]]


@cache
def derive(effects: frozenset[str]):
    """Symbolic element, written with the chord quantities as internal variables (see :data:`CHORD`).

    Returns a dict: ``q``, ``v``, ``vdot``, ``params``, ``internal`` (symbol tuples); ``forces`` (6:
    the port forces on the element at nodes 1 and 2); ``internal_equations`` (the residuals that
    define the internal variables); ``T``, ``U``, ``D``, ``Vg`` (kinetic energy, strain energy,
    Rayleigh function, gravity potential); ``definitions`` (internal symbol -> its closed form).

    The chain rule is done by hand, so every expression stays small: with G = d(beta)/dq =
    (s, -c, 0, -s, c, 0)/l, dl/dq = (-c, -s, 0, c, s, 0) and dt_i/dq = e_(a_i) - G,
    stiffness forces are N dl/dq + M1 dt1/dq + M2 dt2/dq (N = dU/dl, M_i = dU/dt_i), and the inertia
    forces T_r^T M (T_r v' + beta' v_perp) + beta' T_r'^T M v_l - (v_l^T M v_perp) G, where v_l = T_r v
    are the local velocities, v_perp = dv_l/dbeta and beta' = G v = (wl2 - wl1)/l.
    """
    q = [_sym(n) for n in Q_NAMES]
    v = [_sym(n) for n in V_NAMES]
    vd = [_sym("der_" + n) for n in V_NAMES]
    E, A, I, rho, l0, eta, gx, gy = (_sym(n) for n in P_NAMES)
    x1, y1, a1, x2, y2, a2 = q
    # no internal variable may depend on accelerations: it would act like an index-2 variable in the
    # error test (its BDF error estimate does not shrink with h)
    # nor may one be a stiff force (EA times a strain): the error test would see the axial vibration
    # amplified by EA / l0, so the internal forces stay inline in the (index-2) port efforts
    l, c, s, t1, t2, ul1, wl1, ul2, wl2 = (_sym(n) for n in CHORD)
    kb = E * I / l0
    gs = "geometric_stiffening" in effects
    eps = (l - l0) / l0 + ((2 * t1**2 - t1 * t2 + 2 * t2**2) / 30 if gs else 0)
    U = E * A * l0 * eps**2 / 2 + kb * (2 * t1**2 + 2 * t1 * t2 + 2 * t2**2)
    N = N_def = E * A * eps
    M1 = kb * (4 * t1 + 2 * t2) + (N * l0 * (4 * t1 - t2) / 30 if gs else 0)
    M2 = kb * (2 * t1 + 4 * t2) + (N * l0 * (4 * t2 - t1) / 30 if gs else 0)
    # everything below is in the chord frame: dl/dq = (-1, 0, 0, 1, 0, 0), G = (0, -1, 0, 0, 1, 0)/l
    Gl = [0, -1 / l, 0, 0, 1 / l, 0]
    dll = [-1, 0, 0, 1, 0, 0]
    dt1 = [-g for g in Gl]
    dt1[2] = 1
    dt2 = [-g for g in Gl]
    dt2[5] = 1
    fl = [N * dll[k] + M1 * dt1[k] + M2 * dt2[k] for k in range(6)]
    m = rho * A * l0
    M = consistent_mass(m, l0, rho * I, "rotary_inertia" in effects)
    vl = [ul1, wl1, v[2], ul2, wl2, v[5]]
    vperp = [wl1, -ul1, 0, wl2, -ul2, 0]
    al_def = [c * vd[0] + s * vd[1], -s * vd[0] + c * vd[1], vd[2], c * vd[3] + s * vd[4], -s * vd[3] + c * vd[4],
              vd[5]]
    al = al_def
    bdot = (wl2 - wl1) / l
    Mvl = [sum(M[r, k] * vl[k] for k in range(6)) for r in range(6)]
    inner = [sum(M[r, k] * (al[k] + bdot * vperp[k]) for k in range(6)) for r in range(6)]
    part2 = [-Mvl[1], Mvl[0], 0, -Mvl[4], Mvl[3], 0]
    cross = sum(Mvl[k] * vperp[k] for k in range(6))
    fl = [fl[k] + inner[k] + bdot * part2[k] - cross * Gl[k] for k in range(6)]
    T = sum(vl[k] * Mvl[k] for k in range(6)) / 2
    D = sympy.Integer(0)
    if "damping" in effects:
        # rates: l' = ul2 - ul1, t_i' = w_i - beta'
        ldot, t1d, t2d = ul2 - ul1, v[2] - bdot, v[5] - bdot
        epsd = ldot / l0 + ((4 * t1 * t1d - t1d * t2 - t1 * t2d + 4 * t2 * t2d) / 30 if gs else 0)
        Nr = eta * E * A * epsd
        M1r = eta * kb * (4 * t1d + 2 * t2d) + (Nr * l0 * (4 * t1 - t2) / 30 if gs else 0)
        M2r = eta * kb * (2 * t1d + 4 * t2d) + (Nr * l0 * (4 * t2 - t1) / 30 if gs else 0)
        fl = [fl[k] + Nr * dll[k] + M1r * dt1[k] + M2r * dt2[k] for k in range(6)]
        D = eta * (E * A * l0 * epsd**2 / 2 + kb * (2 * t1d**2 + 2 * t1d * t2d + 2 * t2d**2))
    forces = _rotate_to_global(c, s, fl)
    Vg = sympy.Integer(0)
    if "gravity" in effects:
        Vg = -m * (gx * (x1 + x2) + gy * (y1 + y2)) / 2
        forces = [forces[0] - m * gx / 2, forces[1] - m * gy / 2, forces[2],
                  forces[3] - m * gx / 2, forces[4] - m * gy / 2, forces[5]]
    def angle(a):  # branch-free rotation of the cross-section from the chord, |.| < pi
        return sympy.atan2(sympy.sin(a) * c - sympy.cos(a) * s, sympy.cos(a) * c + sympy.sin(a) * s)
    internal_eqs = [l - sympy.sqrt((x2 - x1)**2 + (y2 - y1)**2), l * c - (x2 - x1), l * s - (y2 - y1),
                    t1 - angle(a1), t2 - angle(a2),
                    ul1 - (c * v[0] + s * v[1]), wl1 - (-s * v[0] + c * v[1]),
                    ul2 - (c * v[3] + s * v[4]), wl2 - (-s * v[3] + c * v[4])]
    le = sympy.sqrt((x2 - x1)**2 + (y2 - y1)**2)
    ce, se = (x2 - x1) / le, (y2 - y1) / le
    stage1 = {l: le, c: ce, s: se, ul1: c * v[0] + s * v[1], wl1: -s * v[0] + c * v[1],
              ul2: c * v[3] + s * v[4], wl2: -s * v[3] + c * v[4], N: N_def}
    stage2 = {t1: angle(a1), t2: angle(a2)}
    stage3 = {c: ce, s: se, l: le}
    return {"q": tuple(q), "v": tuple(v), "vdot": tuple(vd), "params": (E, A, I, rho, l0, eta, gx, gy),
            "internal": (l, c, s, t1, t2, ul1, wl1, ul2, wl2), "forces": tuple(forces),
            "internal_equations": tuple(internal_eqs), "T": T, "U": U, "D": D, "Vg": Vg,
            "stages": ({ul1: stage1[ul1], wl1: stage1[wl1],
                       ul2: stage1[ul2], wl2: stage1[wl2]}, stage2, stage3)}


def closed(expr, d):
    """``expr`` with the internal variables replaced by their closed forms in q, v and parameters."""
    expr = sympy.sympify(expr)
    for stage in d["stages"]:
        expr = expr.xreplace(stage)
    return expr


@cache
def energy_functions(effects: frozenset[str]):
    """numpy functions (q..., v..., params...) -> T, U, 2D, Vg, vectorised over arrays."""
    d = derive(effects)
    args = [*d["q"], *d["v"], *d["params"]]
    return tuple(sympy.lambdify(args, closed(expr, d), "numpy") for expr in (d["T"], d["U"], 2 * d["D"], d["Vg"]))
