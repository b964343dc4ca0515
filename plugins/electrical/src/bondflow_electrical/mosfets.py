"""MOS transistors: the level-1 (Shichman-Hodges) n- and p-channel MOSFET with body effect, and
charge-based (charge-conserving) gate and junction capacitances.

Drain current (Shichman & Hodges, IEEE JSSC 3, 1968; as SPICE2/SPICE3's MOS1, ``mos1load.c``), in
the n-channel frame, for v_DS >= 0 (else source and drain swap roles and the current reverses):

    V_T  = VTO + GAMMA (sarg - sqrt(PHI)),  sarg = sqrt(PHI - v_BS) for v_BS <= 0, continued linearly,
           max(0, sqrt(PHI) - v_BS / (2 sqrt(PHI))), above (SPICE's form: C1, no root of a negative);
    beta = KP W / L;  v_GT = v_GS - V_T;
    I_DS = 0                                               v_GT <= 0 (cut-off)
         = beta (1 + LAMBDA v_DS) (v_GT v_DS - v_DS^2 / 2)  0 < v_DS < v_GT (triode)
         = beta (1 + LAMBDA v_DS) v_GT^2 / 2                v_DS >= v_GT (saturation).

The law is continuous with continuous first derivatives at every boundary, so Newton's method and the
BDF see no corner of the current. Each orientation's current is an internal variable, taken at v_DS
clamped to its own side, so that the one not in use is 0 rather than the triode law continued to a
negative v_DS (a variable that jumps would fail the solver's error test).

Charges (effect ``charges``, on by default) are functions Q_x(v) of the terminal voltages, and each
pin's capacitive current is the time derivative of its charge, i_x = dQ_x/dt = sum_j (dQ_x/dv_j) v_j',
with the exact partial derivatives (the capacitances, internal variables) and the derivatives of the
pins' potentials (which makes the nodes' potentials differential variables of the model, as in SPICE's
nodal analysis). The charges of the four pins sum to zero at every instant, so the capacitive currents
sum to zero, and over any cycle of the terminal voltages each pin's net charge is zero, to the
integration's tolerance (a capacitance model whose C(v) are not the derivatives of charge functions,
such as Meyer's, leaves a net charge: Ward & Dutton, IEEE JSSC 13, 1978; Yang, Epler & Chatterjee,
IEEE JSSC 18, 1983; Tsividis, *Operation and Modeling of the MOS Transistor*, 2nd ed., sections 7.4 and
8.3). The intrinsic charges are the quasi-static ones of the square-law model (charge sheet; Tsividis
section 7.4) with Ward-Dutton partitioning of the inversion charge between drain and source, written
in the overdrives at the two ends of the channel, V_s = v_GS - V_T(v_BS) and V_d = v_GD - V_T(v_BD),
each smoothed as sm ln(1 + exp(V / sm)) + 1 mV over sm = 2 Vt (~52 mV: the charge then has no corner at the
threshold or the onset of saturation, where the textbook piecewise model makes the capacitances jump;
the smoothing follows the Enz-Krummenacher-Vittoz interpolation; the drain current is SPICE's, not
smoothed). Per C = W L C'ox, C'ox = eps_ox / TOX:

    Q_I = -(2/3) C (V_s^2 + V_s V_d + V_d^2) / (V_s + V_d)          (V_d -> 0: saturation, 40/60 split)
    Q_D = -(2/15) C (2 V_s^3 + 4 V_s^2 V_d + 6 V_s V_d^2 + 3 V_d^3) / (V_s + V_d)^2,   Q_S = Q_I - Q_D

symmetric in source and drain (Q_D(V_s, V_d) = Q_S(V_d, V_s)), so one formula serves either sign of
v_DS. The bulk holds the accumulation charge below the flat-band voltage V_FB = VTO - PHI - GAMMA
sqrt(PHI) and the depletion charge of the MOS capacitor above it, which stops growing once the channel
forms (at GAMMA times the mean of sqrt(PHI - v_BS) and sqrt(PHI - v_BD)):

    x = v_GB - V_FB, x+ = sm ln(1 + exp(x / sm)),
    Q_B = -C (x - x+) - C smin(GAMMA (sqrt(GAMMA^2/4 + x+) - GAMMA/2), GAMMA (sq_s + sq_d) / 2),
    Q_G = -(Q_D + Q_S + Q_B)                                         (smin: min smoothed over sm)

Added to them: the overlap charges CGSO W v_GS, CGDO W v_GD, CGBO L v_GB (gate against source, drain,
bulk) and the bulk-drain and bulk-source depletion charges of SPICE's junction capacitance,
C_j = CJ0 / (1 - v / PB)^MJ below FC PB and its linear continuation above (SPICE2's), integrated:

    Q_j(v) = CJ0 PB (1 - (1 - v/PB)^(1 - MJ)) / (1 - MJ)                                      v < FC PB
           = Q_j(FC PB) + CJ0 / (1 - FC)^(1 + MJ) ((1 - FC (1 + MJ)) (v - FC PB) + MJ (v^2 - (FC PB)^2) / (2 PB))

with CJ0 = CBD (drain) or CBS (source). The bulk junctions also conduct as diodes, IS (exp(v/Vt) - 1)
(exp continued linearly above ``maxexp``), as in SPICE.

The p-channel device is the n-channel one with every voltage, current and charge reversed (SPICE's
type = -1): its VTO is negative (-0.7 V: on for v_GS < VTO), its KP, GAMMA, PHI, LAMBDA positive.

The defaults are a generic long-channel process (W = 10 um, L = 1 um, TOX = 20 nm), not SPICE's (which
has VTO = 0, KP = 2e-5 A/V^2, GAMMA = 0, LAMBDA = 0, TOX = 1e-7 m and no capacitance).

"""

from __future__ import annotations

from types import SimpleNamespace

import sympy

from bondflow import Component, Param, Var

from .interfaces import pin
from .semiconductors import THERMAL_VOLTAGE_300K, limited_exp

#: permittivity of SiO2 [F/m]: 3.9 eps0 (eps0 = 8.8541878128e-12 F/m, CODATA 2018), as SPICE's
EPS_OX = 3.9 * 8.8541878128e-12

#: the smoothed overdrives' floor, as a fraction of the smoothing voltage (:func:`smoothed`; ~1 mV at 300 K)
OVERDRIVE_FLOOR = 0.02

#: below this fraction of PHI the roots and quotients of branches not taken are kept finite (numpy
#: evaluates every branch of a Piecewise; the taken one never comes near it)
_FLOOR = 1e-12

_PARAMETERS = (
    Param("VTO", "V", 0.7, "zero-bias threshold voltage (negative for a p-channel device)"),
    Param("KP", "A/V**2", 1e-4, "transconductance parameter (mu C'ox)", bounds=">0"),
    Param("GAMMA", "V**0.5", 0.4, "body-effect coefficient", bounds=">=0"),
    Param("PHI", "V", 0.7, "surface potential at strong inversion (2 phi_F)", bounds=">0"),
    Param("LAMBDA", "1/V", 0.02, "channel-length modulation", bounds=">=0"),
    Param("W", "m", 10e-6, "channel width", bounds=">0"),
    Param("L", "m", 1e-6, "channel length", bounds=">0"),
    Param("IS", "A", 1e-14, "bulk junction saturation current", bounds=">=0"),
    Param("Vt", "V", THERMAL_VOLTAGE_300K, "thermal voltage kT/q of the bulk junctions", bounds=">0"),
    Param("maxexp", "", 40.0, "exponent above which the junctions' exp is continued linearly", bounds=">0"),
    Param("TOX", "m", 20e-9, "gate oxide thickness", effect="charges", bounds=">0"),
    Param("EPSOX", "F/m", EPS_OX, "permittivity of the gate oxide", effect="charges", bounds=">0"),
    Param("CGSO", "F/m", 3e-10, "gate-source overlap capacitance per width", effect="charges", bounds=">=0"),
    Param("CGDO", "F/m", 3e-10, "gate-drain overlap capacitance per width", effect="charges", bounds=">=0"),
    Param("CGBO", "F/m", 2e-10, "gate-bulk overlap capacitance per length", effect="charges", bounds=">=0"),
    Param("CBD", "F", 5e-15, "zero-bias bulk-drain junction capacitance", effect="charges", bounds=">=0"),
    Param("CBS", "F", 5e-15, "zero-bias bulk-source junction capacitance", effect="charges", bounds=">=0"),
    Param("PB", "V", 0.8, "bulk junction potential", effect="charges", bounds=">0"),
    Param("MJ", "", 0.5, "bulk junction grading coefficient", effect="charges", bounds="[0, 1)"),
    Param("FC", "", 0.5, "forward-bias depletion capacitance coefficient", effect="charges", bounds="[0, 1)"),
)

def _max(a, b):
    """max(a, b) as a Piecewise: sympy's Max costs seconds to rebuild in large expressions (its
    construction looks for redundant arguments), which the kernel's derivation does many times."""
    return sympy.Piecewise((a, a >= b), (b, True))


def _min(a, b):
    return sympy.Piecewise((a, a <= b), (b, True))


def _sarg(s, vbs):
    """sqrt(PHI - v_BS), continued linearly for v_BS > 0 (SPICE's MOS1)."""
    root = sympy.sqrt(s.PHI)
    return sympy.Piecewise((sympy.sqrt(_max(s.PHI - vbs, _FLOOR * s.PHI)), vbs <= 0),
                           (_max(root - vbs / (2 * root), 0), True))


def forward_current(s, vgt, vds):
    """The n-channel drain current [A] for v_DS >= 0 at v_GT = v_GS - V_T (Shichman-Hodges)."""
    beta = s.KP * s.W / s.L * (1 + s.LAMBDA * vds)
    return sympy.Piecewise((0, vgt <= 0), (beta * (vgt * vds - vds**2 / 2), vds < vgt), (beta * vgt**2 / 2, True))


def softplus(x, scale):
    """scale ln(1 + exp(x / scale)): max(x, 0) smoothed over ``scale`` (exp continued linearly above 40,
    which keeps it finite and changes nothing at that size: ln(1 + e^40) = 40 to 1e-17)."""
    return scale * sympy.log(1 + limited_exp(x / scale, 40))


def smooth_min(a, b, scale):
    """min(a, b) smoothed over ``scale``: -scale ln(exp(-a/scale) + exp(-b/scale)), written so that no
    exponent is positive."""
    lo, gap = sympy.Piecewise((a, a <= b), (b, True)), sympy.Piecewise((b - a, a <= b), (a - b, True))
    return lo - scale * sympy.log(1 + sympy.exp(-gap / scale))


def intrinsic_charges(s, vgs, vds, vbs, sqf, sqr, vsx, vdx, xs):
    """(Q_D, Q_S, Q_B) / (W L C'ox) [V] of the channel in the n-channel frame (the module's formulas), from
    the smoothed overdrives at the source and drain ends ``vsx``, ``vdx`` and the smoothed gate-bulk
    voltage above flat band ``xs``; Q_G = -(Q_D + Q_S + Q_B)."""
    den = vsx + vdx
    q_i = -sympy.Rational(2, 3) * (vsx**2 + vsx * vdx + vdx**2) / den
    q_d = -sympy.Rational(2, 15) * (2 * vsx**3 + 4 * vsx**2 * vdx + 6 * vsx * vdx**2 + 3 * vdx**3) / den**2
    x = vgs - vbs - flat_band(s)
    depletion = s.GAMMA * (sympy.sqrt(s.GAMMA**2 / 4 + xs) - s.GAMMA / 2)
    pinned = s.GAMMA * (sqf + sqr) / 2  # (the depletion charge once the channel has formed)
    q_b = -(x - xs) - smooth_min(depletion, pinned, smoothing(s))
    return q_d, q_i - q_d, q_b


def flat_band(s):
    """V_FB = VTO - PHI - GAMMA sqrt(PHI) [V] (n-channel frame)."""
    return s.VTO - s.PHI - s.GAMMA * sympy.sqrt(s.PHI)


def smoothing(s):
    """The voltage over which the charges' transitions are smoothed: 2 Vt [V] (~52 mV at 300 K)."""
    return 2 * s.Vt


def _junction_charge(cj0, pb, mj, fc, v):
    """SPICE2's depletion charge of a junction at forward voltage v [V] (the module's formula)."""
    vf = fc * pb
    below = cj0 * pb * (1 - (1 - _min(v, vf) / pb) ** (1 - mj)) / (1 - mj)
    at_vf = cj0 * pb * (1 - (1 - fc) ** (1 - mj)) / (1 - mj)
    above = at_vf + cj0 / (1 - fc) ** (1 + mj) * ((1 - fc * (1 + mj)) * (v - vf) + mj * (v**2 - vf**2) / (2 * pb))
    return sympy.Piecewise((below, v < vf), (above, True))


#: internal variables: for each orientation of the channel (f: the laws' drain at the d pin; r: at the
#: s pin), sqrt(PHI - v_B) at the laws' source and the channel current; with charges, the smoothed
#: overdrives at the source and drain ends, the smoothed gate-bulk voltage above flat band, and the
#: partial derivatives of the charges of gate, drain and source in v_GS, v_DS, v_BS (the capacitances,
#: over W L C'ox). They keep each equation small: the charges and their derivatives written out in the
#: pins' voltages made kernels whose derivation took minutes.
_CAPS = tuple(f"c{x}{j}" for x in "gds" for j in ("gs", "ds", "bs"))
_CAP_GUESS = {"cggs": 1.0, "cdds": 0.1, "csbs": -0.1}
_VARIABLES = (Var("sqf", "V**0.5", 0.8, "sqrt(PHI - v_BS), continued linearly above v_BS = 0"),
              Var("sqr", "V**0.5", 0.8, "sqrt(PHI - v_BD), continued linearly above v_BD = 0"),
              Var("ichf", "A", 0.0, "channel current d -> s with the drain at d"),
              Var("ichr", "A", 0.0, "channel current s -> d with the drain at s"),
              Var("vsx", "V", 0.01, "gate overdrive at the source end, smoothed (> 0)", effect="charges"),
              Var("vdx", "V", 0.01, "gate overdrive at the drain end, smoothed (> 0)", effect="charges"),
              Var("xs", "V", 0.5, "gate-bulk voltage above flat band, smoothed (> 0)", effect="charges"),
              # (guessed at the signs and sizes of a device in cut-off: a start's iteration matrix, evaluated
              # before the first Newton iteration, is then not singular)
              *(Var(c, "", _CAP_GUESS.get(c, 0.0), f"d(Q_{c[1].upper()})/d(v_{c[2:].upper()}) / (W L C'ox)",
                    effect="charges") for c in _CAPS))


def node_charges(s, vgs, vds, vbs, sqf, sqr, vsx, vdx, xs):
    """(Q_G, Q_D, Q_S) / (W L C'ox) [V] of the n-channel frame at (v_GS, v_DS, v_BS) [V]: channel, overlap
    and junction charges (the module's formulas); sqf, sqr, vsx, vdx, xs as the variables."""
    C = s.W * s.L * s.EPSOX / s.TOX
    vgd, vbd = vgs - vds, vbs - vds
    q_d, q_s, q_b = intrinsic_charges(s, vgs, vds, vbs, sqf, sqr, vsx, vdx, xs)
    ov_s, ov_d, ov_b = s.CGSO * s.W * vgs / C, s.CGDO * s.W * vgd / C, s.CGBO * s.L * (vgs - vbs) / C
    cbd = _junction_charge(s.CBD, s.PB, s.MJ, s.FC, vbd) / C  # on the bulk; minus that on the drain
    cbs = _junction_charge(s.CBS, s.PB, s.MJ, s.FC, vbs) / C
    return -(q_d + q_s + q_b) + ov_s + ov_d + ov_b, q_d - ov_d - cbd, q_s - ov_s - cbs


def smoothed(s, vgs, vds, vbs, sqf, sqr):
    """(vsx, vdx, xs): the smoothed overdrives at the two ends and gate-bulk voltage above flat band."""
    sm = smoothing(s)
    vt_s = s.VTO + s.GAMMA * (sqf - sympy.sqrt(s.PHI))
    vt_d = s.VTO + s.GAMMA * (sqr - sympy.sqrt(s.PHI))
    # (the overdrives are kept ~1 mV above 0: in deep cut-off the smoothed ones underflow to 1e-30 and the
    # charges' quotients in them lose all digits; 1 mV adds a constant charge there, no current)
    floor = OVERDRIVE_FLOOR * sm
    return (softplus(vgs - vt_s, sm) + floor, softplus(vgs - vds - vt_d, sm) + floor,
            softplus(vgs - vbs - flat_band(s), sm))


def _dsarg(s, v, sq):
    """d sarg / dv at v, given sq = sarg(v)."""
    return sympy.Piecewise((-1 / (2 * sq), v <= 0), (-1 / (2 * sympy.sqrt(s.PHI)), sq > 0), (0, True))


class _MOSFET(Component):
    """Shared by NMOS and PMOS: the n-channel laws in a frame whose voltages and currents are
    ``polarity`` times the pins' (+1 n-channel, -1 p-channel; SPICE's type)."""

    polarity = 1
    ports = (pin("d", "drain"), pin("g", "gate"), pin("s", "source"), pin("b", "bulk (body)"))
    parameters = _PARAMETERS
    variables = _VARIABLES
    effects = {"charges": "gate (square-law, Ward-Dutton), overlap and bulk junction charges; currents dQ/dt"}
    default_effects = ("charges",)

    def equations(self, s):
        k = self.polarity
        charges = "charges" in s.effects
        g, d, src, b = s.g.e, s.d.e, s.s.e, s.b.e
        vgs, vds, vbs = k * (g - src), k * (d - src), k * (b - src)
        vgd, vbd = vgs - vds, vbs - vds
        fwd = vds >= 0
        vto = k * s.VTO  # (a p-channel VTO of -0.7 V is +0.7 V in the n-channel frame)
        vt_f = vto + s.GAMMA * (s.sqf - sympy.sqrt(s.PHI))
        vt_r = vto + s.GAMMA * (s.sqr - sympy.sqrt(s.PHI))
        # (each orientation's current is taken at v_DS clamped to its side, so the one not in use is 0, not
        # the triode law continued to negative v_DS: a variable that jumps would fail the error test)
        # (a Piecewise around the law, not a Piecewise argument: a relational of a Piecewise prints as a
        # select of booleans, which numpy refuses)
        i_f = sympy.Piecewise((forward_current(s, vgs - vt_f, vds), fwd), (0, True))
        i_r = sympy.Piecewise((0, fwd), (forward_current(s, vgd - vt_r, -vds), True))
        laws = [s.sqf - _sarg(s, vbs), s.sqr - _sarg(s, vbd), s.ichf - i_f, s.ichr - i_r]
        ids = k * (s.ichf - s.ichr)  # into d from the channel, pins' frame (one of the two is 0)
        i_bd = k * s.IS * (limited_exp(vbd / s.Vt, s.maxexp) - 1)  # the bulk -> drain diode, pins' frame
        i_bs = k * s.IS * (limited_exp(vbs / s.Vt, s.maxexp) - 1)
        kcl = s.d.f + s.g.f + s.s.f + s.b.f
        if not charges:
            return [s.d.f - (ids - i_bd), s.g.f, s.s.f - (-ids - i_bs), kcl, *laws]
        C = s.W * s.L * s.EPSOX / s.TOX  # the scale of the charges (W L C'ox)
        frame = SimpleNamespace(**{n: getattr(s, n) for n in ("W", "L", "TOX", "EPSOX", "GAMMA", "PHI", "CGSO", "CGDO",
                                                             "CGBO", "CBD", "CBS", "PB", "MJ", "FC", "Vt")},
                                VTO=vto)
        u = sympy.symbols("_ugs _uds _ubs", real=True)  # (differentiated, then replaced by the voltages)
        at = dict(zip(u, (vgs, vds, vbs)))
        inner = (s.vsx, s.vdx, s.xs)
        inner_u = smoothed(frame, *u, s.sqf, s.sqr)
        Q_u = node_charges(frame, *u, s.sqf, s.sqr, *inner)
        # the capacitances d Q_x / d u_j by the chain rule through the internal variables: sqf(v_BS),
        # sqr(v_BD) and the smoothed voltages (functions of u and those)
        dsf, dsr = _dsarg(s, vbs, s.sqf), _dsarg(s, vbd, s.sqr)
        d_sq = [(0, 0), (0, -dsr), (dsf, dsr)]  # (d sqf/du_j, d sqr/du_j)

        def total(e, j):
            """d e / d u_j with sqf, sqr and the smoothed voltages following u."""
            out = sympy.diff(e, u[j]) + sympy.diff(e, s.sqf) * d_sq[j][0] + sympy.diff(e, s.sqr) * d_sq[j][1]
            for sym, o in zip(inner, inner_u):
                de = sympy.diff(e, sym)
                if de != 0:
                    out += de * total(o, j)
            return out

        caps = []
        for x in range(3):
            for j in range(3):
                caps.append(getattr(s, _CAPS[3 * x + j]) - total(Q_u[x], j).xreplace(at))
        laws += [sym - o.xreplace(at) for sym, o in zip(inner, inner_u)]
        # the rates of (v_GS, v_DS, v_BS) in the pins' frame; d/dt (k Q) = sum_j dQ/du_j (k u_j)'
        rate = (s.der(s.g.e) - s.der(s.s.e), s.der(s.d.e) - s.der(s.s.e), s.der(s.b.e) - s.der(s.s.e))
        cap = [C * sum(getattr(s, _CAPS[3 * x + j]) * rate[j] for j in range(3)) for x in range(3)]
        return [s.g.f - cap[0], s.d.f - (ids - i_bd + cap[1]), s.s.f - (-ids - i_bs + cap[2]), kcl,
                *caps, *laws]


def drain_current(vgs: float, vds: float, vbs: float, *, VTO: float = 0.7, KP: float = 1e-4, GAMMA: float = 0.4,
                  PHI: float = 0.7, LAMBDA: float = 0.02, W: float = 10e-6, L: float = 1e-6) -> float:
    """The level-1 n-channel drain current [A] at the given voltages [V] (numbers; for checks)."""
    import math

    if vds < 0:
        return -drain_current(vgs - vds, -vds, vbs - vds, VTO=VTO, KP=KP, GAMMA=GAMMA, PHI=PHI, LAMBDA=LAMBDA,
                              W=W, L=L)
    sarg = math.sqrt(PHI - vbs) if vbs <= 0 else max(0.0, math.sqrt(PHI) - vbs / (2 * math.sqrt(PHI)))
    vgt = vgs - (VTO + GAMMA * (sarg - math.sqrt(PHI)))
    beta = KP * W / L * (1 + LAMBDA * vds)
    if vgt <= 0:
        return 0.0
    return beta * (vgt * vds - vds**2 / 2) if vds < vgt else beta * vgt**2 / 2


def terminal_charges(device: Component, v: dict[str, object]) -> dict[str, object]:
    """The charges [C] of the pins g, d, s, b of ``device`` (an NMOS or PMOS, its parameters as given) at
    pin potentials ``v`` (name -> number or numpy array [V]): the charge functions of the module, for
    checks; they sum to zero."""
    import numpy as np

    p = {d.name: device.si_value(d, d.unit) for d in device.active_parameters()}
    k = device.polarity
    ns = SimpleNamespace(**{n: sympy.Float(x) for n, x in p.items()})
    ns.VTO = sympy.Float(k * p["VTO"])
    u = sympy.symbols("vgs vds vbs", real=True)
    sqs = sympy.symbols("sqf sqr", real=True)
    inner = sympy.symbols("vsx vdx xs", real=True)
    # in stages, each a function of plain symbols (a Piecewise put into another's condition would print as
    # a select of booleans)
    f_sq = sympy.lambdify(u, [_sarg(ns, u[2]), _sarg(ns, u[2] - u[1])], "numpy")
    f_inner = sympy.lambdify([*u, *sqs], list(smoothed(ns, *u, *sqs)), "numpy")
    f_q = sympy.lambdify([*u, *sqs, *inner], list(node_charges(ns, *u, *sqs, *inner)), "numpy")
    C = p["W"] * p["L"] * p["EPSOX"] / p["TOX"]
    g, d, s_, b = (np.asarray(v[x], dtype=float) for x in "gdsb")
    uu = np.broadcast_arrays(k * (g - s_), k * (d - s_), k * (b - s_))
    sq = [np.broadcast_to(x, uu[0].shape) for x in f_sq(*uu)]
    inn = [np.broadcast_to(x, uu[0].shape) for x in f_inner(*uu, *sq)]
    qg, qd, qs = (C * k * np.asarray(x, dtype=float) for x in f_q(*uu, *sq, *inn))
    return {"g": qg, "d": qd, "s": qs, "b": -(qg + qd + qs)}


_DOC = """{title}

Level 1 (Shichman-Hodges) with body effect, as SPICE2/3's MOS1, and charge-conserving gate, overlap
and junction charges (effect ``charges``); the laws and their sources are in :mod:`bondflow_electrical.mosfets`.
{polarity}

Ports: d (drain), g (gate), s (source), b (bulk) (pins; flow = current into the pin).
Parameters: VTO [V] = {vto} (zero-bias threshold{vto_note}); KP [A/V**2] = 1e-4 (mu C'ox);
GAMMA [V**0.5] = 0.4 (body effect); PHI [V] = 0.7 (surface potential); LAMBDA [1/V] = 0.02
(channel-length modulation); W [m] = 1e-5 (channel width); L [m] = 1e-6 (channel length; beta =
KP W / L); IS [A] = 1e-14 (bulk junction saturation current); Vt [V] = 0.025852 (thermal voltage);
maxexp [1] = 40; with ``charges``: TOX [m] = 2e-8 (oxide thickness); EPSOX [F/m] = 3.4532e-11 (oxide
permittivity, 3.9 eps0 for SiO2; C'ox = EPSOX / TOX);
CGSO [F/m] = 3e-10, CGDO [F/m] = 3e-10 (overlap per width); CGBO [F/m] = 2e-10 (per length);
CBD [F] = 5e-15, CBS [F] = 5e-15 (zero-bias junction capacitances); PB [V] = 0.8 (junction
potential); MJ [1] = 0.5 (grading); FC [1] = 0.5 (forward-bias coefficient).
States: none (with ``charges`` the pins' potentials are differentiated: i = dQ(v)/dt).
Variables: sqf, sqr [V**0.5] (sqrt(PHI - v_BS), sqrt(PHI - v_BD)); ichf, ichr [A] (the channel current
with the drain at d, and with it at s); with ``charges``: vsx, vdx [V] (the smoothed overdrives at the
source and drain ends), xs [V] (the smoothed gate-bulk voltage above flat band), cggs .. csbs [1] (the
capacitances dQ_x/dv_j over W L C'ox, x in g, d, s and j in gs, ds, bs).
Effects: charges (default on): the gate, overlap and junction charges; off, the device is static
(no gate current).
Equations: {frame}; ichf = I(v_GS - V_T(v_BS), v_DS), ichr = I(v_GD - V_T(v_BD), -v_DS) with
I(v_GT, v) = 0 (v_GT <= 0), beta (1 + LAMBDA v) (v_GT v - v^2/2) (v < v_GT: triode), beta (1 + LAMBDA v)
v_GT^2 / 2 (saturation), V_T = VTO' + GAMMA (sq - sqrt(PHI)); I_DS = ichf (v_DS >= 0) or -ichr;
d.f = {k}I_DS - i_BD + C sum_j c_dj v_j', g.f = C sum_j c_gj v_j', s.f = -{k}I_DS - i_BS +
C sum_j c_sj v_j', d.f + g.f + s.f + b.f = 0 (v_j' the rates of the pins' v_GS, v_DS, v_BS; C = W L C'ox),
with the junction diodes i_BD, i_BS = {k}IS (exp(v/Vt) - 1) at v_BD, v_BS and c_xj the derivatives of the
module's charges Q_G, Q_D - Q_BD, Q_S - Q_BS.
"""


class NMOS(_MOSFET):
    __doc__ = _DOC.format(title="n-channel MOSFET, level 1.", polarity="", vto="0.7", vto_note="",
                          frame="with v_GS = g.e - s.e, v_DS = d.e - s.e, v_BS = b.e - s.e and VTO' = VTO",
                          k="")
    polarity = 1


class PMOS(_MOSFET):
    __doc__ = _DOC.format(
        title="p-channel MOSFET, level 1.",
        polarity="The n-channel laws with every voltage, current and charge reversed (SPICE's type = -1).",
        vto="-0.7", vto_note=", negative: on for v_GS < VTO",
        frame="with the voltages reversed, v_GS = s.e - g.e, v_DS = s.e - d.e, v_BS = s.e - b.e, and VTO' = -VTO",
        k="-")
    polarity = -1
    parameters = tuple(Param(p.name, p.unit, -0.7, p.doc, p.effect) if p.name == "VTO" else p for p in _PARAMETERS)


__all__ = ["NMOS", "PMOS", "drain_current", "forward_current", "node_charges", "terminal_charges", "EPS_OX"]
