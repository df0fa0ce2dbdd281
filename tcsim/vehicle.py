"""Vehicle-track model: parameters and the equations of relative motion.

An 18-degree-of-freedom model of a 2-axle freight car on a flexible track
(MODEL.md §1): car body (x, y, z, roll, pitch, yaw), two wheelsets (y, z,
roll, yaw; spin not a DOF: quasi-static free rolling by default, or the
nominal v / r0, D9a) and two lumped track masses (lateral,
vertical). Every body is described relative to its own track-based moving
frame (body at s, leading wheelset and its track mass at s + a, trailing at
s - a) and every term of the frame motion is kept:

    a_abs = a0 + eps x r + omega x (omega x r) + 2 omega x v_rel + a_rel

with a0, omega, eps and gravity taken from `tcsim.track.Route.frame_table`.
The derivation (and every sign) is written out in docs/dynamics.md; the
equation numbers (D1)... in the code refer to it.

Contact: the contact table (tcsim.contact, fields of docs/INTERFACES.md) gives
the rigid contact geometry as a function of the wheelset's lateral
displacement relative to the rail; the normal force follows from the elastic
approach by Hertz (tcsim.hertz, Eq. 7 there), the tangential forces from
FASTSIM (tcsim.creep) with creepages derived from the relative velocity of
the wheel's and the rail's material points at the contact point (D10-D13).

State vector y (36): q (18 positions) then u = dq/dt (18):

    0..5   body x, y, z [m], roll, pitch, yaw [rad] (relative to the body frame;
           z measured from the nominal centre-of-mass height h_cg)
    6..9   leading wheelset (frame at s + a): y, z [m], roll, yaw [rad]
    10..13 trailing wheelset (frame at s - a): y, z, roll, yaw
    14, 15 leading track mass: y, z [m]
    16, 17 trailing track mass: y, z [m]

References
----------
[1] Woznica P., Zboinski K., "Optimisation of polynomial railway transition
    curves of even degrees" (../shared/paper/), Section 2.1.
[2] Zboinski K. (2012), the "generalised approach" of relative motion
    (cited by [1]; not available here - MODEL.md is the specification).
[3] Kalker J.J. (1982), FASTSIM (see tcsim.creep).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .constants import GRAVITY

from .contact import NCF, NS, contact_lookup, pack_contact
from .creep import DEFAULT_NX, DEFAULT_NY, fastsim, kalker_coefficients_nb
from .hertz import contact_modulus, hertz_contact_nb
from .track import grid_cell, interp_row

__all__ = [
    "BodyParams", "WheelsetParams", "SuspensionParams", "VehicleParams", "TrackParams",
    "NQ", "NY", "NAUX", "NS", "NCF", "WK_SIZE", "WK_FLAG", "pack_params", "pack_contact", "contact_lookup",
    "accelerations", "ConeContactTable", "geometry_table", "NGEO",
]

NQ = 18
NY = 2 * NQ

# ---------------------------------------------------------------- parameters


@dataclass(frozen=True)
class BodyParams:
    """Car body.

    mass [kg]; I_roll, I_pitch, I_yaw [kg m^2] about the centre of mass;
    h_cg [m] height of the centre of mass above rail top.
    """

    mass: float
    I_roll: float
    I_pitch: float
    I_yaw: float
    h_cg: float


@dataclass(frozen=True)
class WheelsetParams:
    """Wheelset (both wheelsets alike).

    mass [kg]; I_roll [kg m^2] roll = yaw inertia; I_spin [kg m^2] about the
    axle. The nominal rolling radius r0 is taken from the contact table (its
    centred rolling radius), so that spin v / r0 is pure rolling there.
    spin: "nominal" - spin v / r0 (MODEL.md §1; a displaced wheelset then keeps
    a common longitudinal creepage 1 - r_mean / r0 on both wheels), or
    "free_rolling" - the spin (still not a DOF) is the quasi-static value of
    an unbraked axle, zero net creep torque in Kalker's linear theory (D9a).
    """

    mass: float
    I_roll: float
    I_spin: float
    spin: str = "free_rolling"

    def __post_init__(self):
        if self.spin not in ("nominal", "free_rolling"):
            raise ValueError(f"wheelset.spin must be 'nominal' or 'free_rolling'; got {self.spin!r}")


@dataclass(frozen=True)
class SuspensionParams:
    """Linear suspension, one spring + damper per corner in x, y, z.

    a [m] semi-wheelbase; b_s [m] lateral semi-spacing of the suspension;
    h_s [m] height of the body-side attachment above the axle centre (the
    axle-box side is at the axle centre); k_x, k_y, k_z [N/m] per corner;
    c_x, c_y, c_z [N s/m] per corner.
    """

    a: float
    b_s: float
    h_s: float
    k_x: float
    k_y: float
    k_z: float
    c_x: float
    c_y: float
    c_z: float


@dataclass(frozen=True)
class VehicleParams:
    """The vehicle (MODEL.md §4, set `hsfv1`, ASSUMED values)."""

    name: str
    body: BodyParams
    wheelset: WheelsetParams
    suspension: SuspensionParams

    def static_wheel_load(self, g: float = GRAVITY) -> float:
        """(m_body / 4 + m_wheelset / 2) g [N] (MODEL.md §4)."""
        return (self.body.mass / 4.0 + self.wheelset.mass / 2.0) * g


@dataclass(frozen=True)
class TrackParams:
    """Lumped track under each wheelset (both rails lumped), MODEL.md §4.

    m_y, m_z [kg] lateral and vertical track mass; k_y, c_y [N/m, N s/m]
    lateral stiffness and damping to ground; k_z, c_z vertical.
    """

    name: str
    m_y: float
    m_z: float
    k_y: float
    c_y: float
    k_z: float
    c_z: float


# parameter vector layout (numba side)
(P_MB, P_IBX, P_IBY, P_IBZ, P_HCG, P_MW, P_IWX, P_IWY, P_R0, P_A, P_BS, P_HS,
 P_KX, P_KY, P_KZ, P_CX, P_CY, P_CZ, P_MTY, P_MTZ, P_KTY, P_CTY, P_KTZ, P_CTZ,
 P_V, P_MU, P_G, P_NU, P_ESTAR, P_NX, P_NY, P_FREE, P_FREELOAD, P_CREEP, P_S0, P_SPIN) = range(36)
NP = 36


def pack_params(vehicle: VehicleParams, track: TrackParams, *, v: float, r0: float,
                mu: float, G: float, nu: float, nx: int = DEFAULT_NX, ny: int = DEFAULT_NY, free_wheelset: bool = False,
                free_load: float = 0.0, creep: bool = True, s_start: float = 0.0) -> np.ndarray:
    """Flat float64 parameter vector for the numba right-hand side.

    v [m/s] speed; r0 [m] nominal rolling radius (spin v / r0); mu [-]
    friction coefficient, G [Pa] shear modulus, nu [-] Poisson's ratio of
    wheel and rail (from the contact parameters, conf/contact);
    free_wheelset: body frozen, suspension replaced by a constant vertical
    load `free_load` [N] per wheelset (MODEL.md §6 checks 8, 9);
    creep: False switches tangential forces off (static problem);
    s_start [m] arc length of the body frame at t = 0.
    """
    b, w, s = vehicle.body, vehicle.wheelset, vehicle.suspension
    p = np.zeros(NP)
    p[P_MB], p[P_IBX], p[P_IBY], p[P_IBZ], p[P_HCG] = b.mass, b.I_roll, b.I_pitch, b.I_yaw, b.h_cg
    p[P_MW], p[P_IWX], p[P_IWY], p[P_R0] = w.mass, w.I_roll, w.I_spin, r0
    p[P_A], p[P_BS], p[P_HS] = s.a, s.b_s, s.h_s
    p[P_KX], p[P_KY], p[P_KZ], p[P_CX], p[P_CY], p[P_CZ] = s.k_x, s.k_y, s.k_z, s.c_x, s.c_y, s.c_z
    p[P_MTY], p[P_MTZ], p[P_KTY], p[P_CTY], p[P_KTZ], p[P_CTZ] = (
        track.m_y, track.m_z, track.k_y, track.c_y, track.k_z, track.c_z)
    p[P_V], p[P_MU], p[P_G], p[P_NU] = v, mu, G, nu
    p[P_ESTAR] = contact_modulus(G, nu)
    p[P_NX], p[P_NY] = nx, ny
    p[P_FREE], p[P_FREELOAD], p[P_CREEP], p[P_S0] = float(free_wheelset), free_load, float(creep), s_start
    p[P_SPIN] = 1.0 if w.spin == "free_rolling" else 0.0
    for nm, val in (("body.mass", b.mass), ("wheelset.mass", w.mass), ("track.m_y", track.m_y),
                    ("track.m_z", track.m_z), ("r0", r0)):
        if not val > 0:
            raise ValueError(f"{nm} must be > 0; got {val!r}")
    return p


# ------------------------------------------------------------ contact table
# The packed layout of the contact table (NS, NCF, pack_contact, contact_lookup) is
# tcsim.contact's; the work-array layout of `accelerations` is this module's.
CSW = 23       # scratch values per active contact in `accelerations`
WK_CS = 190    # their offset in the work array
WK_CC = WK_CS + 2 * NS * CSW  # contact contributions to the accumulators 6..25 of the last full evaluation
WK_FLAG = WK_CC + 20           # 1: reuse them (state change that leaves the contacts alone, e.g. body DOFs)
WK_SIZE = WK_FLAG + 1          # length of the work array of `accelerations`


class ConeContactTable:
    """Analytic contact table of a conical wheel on knife-edge rails: tread
    conicity `conicity` [-] (rolling radius r0 + conicity * y on the left
    wheel), a flange of angle `flange_angle` [rad] from lateral clearance
    `flange_gap` [m], contact points at +-b0 [m]; rail lateral radius
    `rail_radius` [m] for the Hertz curvatures. Used by the tests (an
    independent profile pair with exactly known conicity) and as the
    development stand-in for tcsim.contact. Fields as docs/INTERFACES.md.
    """

    def __init__(self, conicity=0.05, r0=0.46, b0=0.75, flange_gap=0.007, flange_angle=math.radians(70.0),
                 rail_radius=0.3, y_max=0.015, n=3001, mu=0.3, G=8.0e10, nu=0.28):
        self.r0, self.b0, self.conicity = r0, b0, conicity
        self.mu, self.G, self.nu = mu, G, nu
        y = np.linspace(-y_max, y_max, n)
        self.y = y
        self.y0, self.dy = float(y[0]), float(y[1] - y[0])
        tf = math.tan(flange_angle)
        gap = np.full((n, 2, 2), np.inf)
        r = np.zeros((n, 2, 2))
        delta = np.zeros((n, 2, 2))
        yw = np.zeros((n, 2, 2))
        yr = np.zeros((n, 2, 2))
        zr = np.zeros((n, 2, 2))
        A = np.zeros((n, 2, 2))
        B = np.zeros((n, 2, 2))
        for wi, sgn in ((0, 1.0), (1, -1.0)):
            e = sgn * y  # displacement towards this wheel's flange
            dr = conicity * e + (tf - conicity) * np.maximum(e - flange_gap, 0.0)
            r[:, wi, 0] = r0 + dr
            delta[:, wi, 0] = np.where(e > flange_gap, flange_angle, math.atan(conicity))
            yw[:, wi, 0] = sgn * b0 - y
            yr[:, wi, 0] = sgn * b0
            gap[:, wi, 0] = 0.0
            A[:, wi, 0] = 0.5 / r[:, wi, 0]
            B[:, wi, 0] = 0.5 / rail_radius
        self.gap, self.r, self.delta, self.yw, self.yr, self.zr, self.A, self.B = gap, r, delta, yw, yr, zr, A, B
        self.roll = (r[:, 0, 0] - r[:, 1, 0]) / (2.0 * b0)
        self.dz = 0.5 * (r[:, 0, 0] + r[:, 1, 0]) - r0


# -------------------------------------------------- frame-relative geometry
# per wheelset k (0 leading at s + a, 1 trailing at s - a): origin d (3) of its
# frame in the body frame, then R (row-major 3x3): body-frame components of
# the wheelset frame's axes (v_body = R v_ws).
NGEO = 24


def _frame_angles(route, s):
    """Heading psi, pitch theta, roll phi [rad] of the track-plane frame
    R(s) = Rz(psi) Ry(theta) Rx(phi) (tcsim.track conventions) and the
    centre-line position (n, 3) [m] on the grid s."""
    p = route.centre_line(s) if s.min() >= 0 else None
    # centre_line integrates from 0; extend back linearly on the straight
    if p is None:
        pos = route.centre_line(np.maximum(s, 0.0))
        pos[:, 0] = np.where(s < 0, s, pos[:, 0])
        p = pos
    kap = route.curvature(s)
    # heading psi: consistent with centre_line (trapezoid of kappa from 0)
    ds = np.diff(s)
    psi = np.concatenate([[0.0], np.cumsum(0.5 * (kap[1:] + kap[:-1]) * ds)])
    psi -= np.interp(0.0, s, psi) if s[0] < 0 else 0.0
    h, i, _, _ = route.superelevation_derivs(s)
    th = -np.arctan(0.5 * i)
    phi = route.cant(s)
    return psi, th, phi, np.ascontiguousarray(p)


def _frame_rotations(route, s):
    """Orientation R(s) = Rz(psi) Ry(theta) Rx(phi) of the track-plane frame
    (tcsim.track conventions) and the centre-line position, shape (n,3,3), (n,3)."""
    psi, th, phi, p = _frame_angles(route, s)
    R = np.empty((s.shape[0], 3, 3))
    _rotations(psi, th, phi, R)
    return R, p


@njit(cache=True)
def _rotations(psi, th, phi, R):
    """R[j] = Rz(psi_j) Ry(theta_j) Rx(phi_j) (n, 3, 3)."""
    for j in range(psi.shape[0]):
        cps, sps = math.cos(psi[j]), math.sin(psi[j])
        ct, st = math.cos(th[j]), math.sin(th[j])
        cp, sp = math.cos(phi[j]), math.sin(phi[j])
        # A = Rz Ry, then R = A Rx
        a00, a01, a02 = cps * ct, -sps, cps * st
        a10, a11, a12 = sps * ct, cps, sps * st
        a20, a21, a22 = -st, 0.0, ct
        R[j, 0, 0], R[j, 0, 1], R[j, 0, 2] = a00, a01 * cp + a02 * sp, -a01 * sp + a02 * cp
        R[j, 1, 0], R[j, 1, 1], R[j, 1, 2] = a10, a11 * cp + a12 * sp, -a11 * sp + a12 * cp
        R[j, 2, 0], R[j, 2, 1], R[j, 2, 2] = a20, a21 * cp + a22 * sp, -a21 * sp + a22 * cp


@njit(cache=True)
def _geometry_kernel(R, pg, lo, ds, s0, n, a, out):
    """(D3) relative pose of the wheelset frames at s +- a in the body frame
    at s = s0 + j ds: d = Rb^T (p_w - p_b), R_bw = Rb^T Rw (row-major), with
    R, pg on the grid lo + i ds (nearest rotation, linear position)."""
    m = R.shape[0]
    d = np.zeros(3)
    for j in range(n):
        s = s0 + ds * j
        for k in range(2):
            off = a if k == 0 else -a
            ib = int(np.rint((s - lo) / ds))
            iw = int(np.rint((s + off - lo) / ds))
            ib = min(max(ib, 0), m - 1)
            iw = min(max(iw, 0), m - 1)
            for c in range(3):
                # linear interpolation of the centre line (uniform grid)
                tb = min(max((s - lo) / ds, 0.0), m - 1.000001)
                tw = min(max((s + off - lo) / ds, 0.0), m - 1.000001)
                jb, jw = int(tb), int(tw)
                pb = pg[jb, c] + (tb - jb) * (pg[jb + 1, c] - pg[jb, c])
                pw = pg[jw, c] + (tw - jw) * (pg[jw + 1, c] - pg[jw, c])
                d[c] = pw - pb
            for i in range(3):
                out[j, 12 * k + i] = R[ib, 0, i] * d[0] + R[ib, 1, i] * d[1] + R[ib, 2, i] * d[2]
                for l in range(3):
                    out[j, 12 * k + 3 + 3 * i + l] = (R[ib, 0, i] * R[iw, 0, l] + R[ib, 1, i] * R[iw, 1, l]
                                                      + R[ib, 2, i] * R[iw, 2, l])


def geometry_table(route, s0: float, ds: float, n: int, a: float) -> np.ndarray:
    """Pose of the wheelset frames (at s + a and s - a) relative to the body
    frame at s, on the grid s = s0 + j ds, shape (n, NGEO): (D3) of
    docs/dynamics.md, computed from the exact frame orientation
    Rz(psi) Ry(theta) Rx(phi) and the centre line of tcsim.track."""
    lo, hi = s0 - a - ds, s0 + ds * (n - 1) + a + ds
    sg = np.arange(lo, hi + 0.5 * ds, ds)
    Rg, pg = _frame_rotations(route, sg)
    out = np.empty((n, NGEO))
    _geometry_kernel(Rg, pg, lo, ds, s0, n, a, out)
    return np.ascontiguousarray(out)


# ------------------------------------------------------- right-hand side
# aux layout (per evaluation)
AUX_YDD, AUX_AFELT, AUX_AFELT_BODY, AUX_YDOT_JUMP = 0, 1, 2, 3
AUX_W0 = 4  # per wheel i (0: lead left, 1: lead right, 2: trail left, 3: trail right)
W_Q, W_Y, W_XI, W_ETA, W_SPIN, W_FX, W_FY, W_N, W_ACTIVE = range(9)
NW = 9
NAUX = AUX_W0 + 4 * NW


@njit(cache=True, inline="always")
def _cross(ax, ay, az, bx, by, bz):
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=True, inline="always")
def _approach(gap, cd, sd, sw, r, yw, dzc, dphi, cr, sr):
    """Normal elastic approach [m] (> 0: compressed) of a contact candidate
    (D8). The wheelset deviates from the table's rigid pose (roll phi_t,
    cr, sr = its cos, sin) by dzc [m] (height) and dphi [rad] (roll); its
    contact point, (yw, -r) from the axle centre in wheelset axes, moves in
    track (y, z) by dphi (r cos phi_t - yw sin phi_t, yw cos phi_t + r sin phi_t)
    + (0, dzc), which is projected on the normal n = (-s_w sin(delta),
    cos(delta)) the rail exerts on the wheel (cd, sd = cos, sin of delta;
    s_w = +1 left, -1 right):
    pen = -gap - dz_c cos(delta) + s_w dy_c sin(delta)."""
    dyc = dphi * (r * cr - yw * sr)
    dzp = dzc + dphi * (yw * cr + r * sr)
    return -gap - dzp * cd + sw * dyc * sd


@njit(cache=True)
def accelerations(t, y, p, fdata, fs0, fds, gdata, ctab, dydt, aux, wk):
    """Right-hand side dy/dt of the 36 first-order equations (allocation free).

    Parameters
    ----------
    t : time [s]; the body frame is at s = s_start + v t.
    y : state (36,) (module docstring).
    p : parameters from `pack_params`.
    fdata, fs0, fds : FrameTable data, s0 [m], ds [m].
    gdata : `geometry_table` on the same grid.
    ctab : `pack_contact` array.
    dydt : output (36,).
    aux : output (NAUX,): body relative and felt accelerations, per-wheel
        Q, Y [N], creepages (of the wheel's most loaded contact), creep
        forces Fx, Fy [N] (contact-plane, summed over the wheel's contacts),
        total normal force [N], number of active contacts.
    wk : work array (>= WK_SIZE,).

    Returns 0 (ok) or 1 (a non-finite value met).
    """
    v = p[P_V]
    a = p[P_A]
    sb = p[P_S0] + v * t
    fb = wk[0:15]
    fw0 = wk[15:30]
    fw1 = wk[30:45]
    geo = wk[45:45 + NGEO]
    cout = wk[70:70 + NCF]
    acc = wk[140:180]  # force accumulators (after cout = wk[70:70 + NCF], NCF <= 70)
    for i in range(40):
        acc[i] = 0.0
    interp_row(fdata, fs0, fds, sb, fb)
    interp_row(fdata, fs0, fds, sb + a, fw0)
    interp_row(fdata, fs0, fds, sb - a, fw1)
    interp_row(gdata, fs0, fds, sb, geo)
    for i in range(NAUX):
        aux[i] = 0.0
    for i in range(NQ):
        dydt[i] = y[NQ + i]

    mb, hcg = p[P_MB], p[P_HCG]
    r0 = p[P_R0]
    bs, hs = p[P_BS], p[P_HS]
    free = p[P_FREE] > 0.5
    # body state
    xb, yb, zb, thx, thy, thz = y[0], y[1], y[2], y[3], y[4], y[5]
    uxb, uyb, uzb, wbx, wby, wbz = y[18], y[19], y[20], y[21], y[22], y[23]
    rbx, rby, rbz = xb, yb, hcg + zb
    # accumulators: 0..2 body F, 3..5 body M, per wheelset k: 6+8k .. (F 3, M 3)
    # per track mass k: 22 + 2k (Fy, Fz)
    # ---------------------------------------------------- suspension (D4-D6)
    for k in range(2):
        ak = a if k == 0 else -a
        qo = 6 + 4 * k
        wy, wz, wphi, wpsi = y[qo], y[qo + 1], y[qo + 2], y[qo + 3]
        vy, vz, vphi, vpsi = y[NQ + qo], y[NQ + qo + 1], y[NQ + qo + 2], y[NQ + qo + 3]
        gk = 12 * k
        dx, dy_, dz = geo[gk], geo[gk + 1], geo[gk + 2]
        R00, R01, R02 = geo[gk + 3], geo[gk + 4], geo[gk + 5]
        R10, R11, R12 = geo[gk + 6], geo[gk + 7], geo[gk + 8]
        R20, R21, R22 = geo[gk + 9], geo[gk + 10], geo[gk + 11]
        fw = fw0 if k == 0 else fw1
        # frame angular velocities (own axes)
        obx, oby, obz = fb[3], fb[4], fb[5]
        owx, owy, owz = fw[3], fw[4], fw[5]
        # relative angular velocity of ws frame w.r.t. body frame, body axes (D3)
        orx = R00 * owx + R01 * owy + R02 * owz - obx
        ory = R10 * owx + R11 * owy + R12 * owz - oby
        orz = R20 * owx + R21 * owy + R22 * owz - obz
        # velocity of the ws frame origin relative to the body frame (D3)
        cx_, cy_, cz_ = _cross(obx, oby, obz, dx, dy_, dz)
        ddx = v * R00 - v - cx_
        ddy = v * R10 - cy_
        ddz = v * R20 - cz_
        for j in range(2):
            sg = 1.0 if j == 0 else -1.0
            if free:
                # constant vertical load at the axle box, wheelset axes
                fzw = -0.5 * p[P_FREELOAD]
                rwx, rwy, rwz = -wpsi * sg * bs, sg * bs, wphi * sg * bs
                mx, my, mz = _cross(rwx, rwy, rwz, 0.0, 0.0, fzw)
                acc[6 + 8 * k + 2] += fzw
                acc[6 + 8 * k + 3] += mx
                acc[6 + 8 * k + 5] += mz
                continue
            # body attachment (D4)
            pbx, pby, pbz = ak, sg * bs, r0 + hs - hcg
            tx, ty, tz = _cross(thx, thy, thz, pbx, pby, pbz)
            lbx, lby, lbz = pbx + tx, pby + ty, pbz + tz  # lever from CoM
            Pbx, Pby, Pbz = rbx + lbx, rby + lby, rbz + lbz
            ex, ey, ez = _cross(wbx, wby, wbz, pbx, pby, pbz)
            vbx, vby, vbz = uxb + ex, uyb + ey, uzb + ez
            # wheelset attachment in ws frame: centre (0, wy, r0+wz) + theta_w x (0, sg bs, 0)
            lwx, lwy, lwz = -wpsi * sg * bs, sg * bs, wphi * sg * bs
            Pwx, Pwy, Pwz = lwx, wy + lwy, r0 + wz + lwz
            vwx, vwy, vwz = -vpsi * sg * bs, vy, vz + vphi * sg * bs
            # to body frame (D5)
            Qx = R00 * Pwx + R01 * Pwy + R02 * Pwz
            Qy = R10 * Pwx + R11 * Pwy + R12 * Pwz
            Qz = R20 * Pwx + R21 * Pwy + R22 * Pwz
            o1, o2, o3 = _cross(orx, ory, orz, Qx, Qy, Qz)
            VQx = ddx + o1 + R00 * vwx + R01 * vwy + R02 * vwz
            VQy = ddy + o2 + R10 * vwx + R11 * vwy + R12 * vwz
            VQz = ddz + o3 + R20 * vwx + R21 * vwy + R22 * vwz
            Dx = Pbx - (dx + Qx)
            Dy = Pby - (dy_ + Qy)
            Dz = Pbz - (dz + Qz) - hs
            Fx = -(p[P_KX] * Dx + p[P_CX] * (vbx - VQx))
            Fy = -(p[P_KY] * Dy + p[P_CY] * (vby - VQy))
            Fz = -(p[P_KZ] * Dz + p[P_CZ] * (vbz - VQz))
            acc[0] += Fx
            acc[1] += Fy
            acc[2] += Fz
            mx, my, mz = _cross(lbx, lby, lbz, Fx, Fy, Fz)
            acc[3] += mx
            acc[4] += my
            acc[5] += mz
            # reaction on the wheelset, wheelset axes: -R^T F (D6)
            gx = -(R00 * Fx + R10 * Fy + R20 * Fz)
            gy = -(R01 * Fx + R11 * Fy + R21 * Fz)
            gz = -(R02 * Fx + R12 * Fy + R22 * Fz)
            acc[6 + 8 * k + 0] += gx
            acc[6 + 8 * k + 1] += gy
            acc[6 + 8 * k + 2] += gz
            mx, my, mz = _cross(lwx, lwy, lwz, gx, gy, gz)
            acc[6 + 8 * k + 3] += mx
            acc[6 + 8 * k + 4] += my
            acc[6 + 8 * k + 5] += mz

    # ------------------------------------------------ wheel-rail contact (D8-D13)
    mu, G, nu, Es = p[P_MU], p[P_G], p[P_NU], p[P_ESTAR]
    nx, ny = int(p[P_NX]), int(p[P_NY])
    creep_on = p[P_CREEP] > 0.5
    Om0 = v / r0  # prescribed spin relative to the frame (D9)
    free_roll = p[P_SPIN] > 0.5
    cs = wk[WK_CS:WK_CS + 2 * NS * CSW]   # active contacts of one wheelset
    cc = wk[WK_CC:WK_CC + 20]
    reuse = wk[WK_FLAG] > 0.5
    ok = 0
    if reuse:
        # the contact forces depend on the wheelset and track states and t
        # only: the caller changed none of them since the last full call
        for i in range(20):
            acc[6 + i] += cc[i]
    else:
        for i in range(20):
            cc[i] = acc[6 + i]
    for k in range(2):
        if reuse:
            break
        qo = 6 + 4 * k
        wy, wz, wphi, wpsi = y[qo], y[qo + 1], y[qo + 2], y[qo + 3]
        vy, vz, vphi, vpsi = y[NQ + qo], y[NQ + qo + 1], y[NQ + qo + 2], y[NQ + qo + 3]
        to = 14 + 2 * k
        yt, zt = y[to], y[to + 1]
        vyt, vzt = y[NQ + to], y[NQ + to + 1]
        fw = fw0 if k == 0 else fw1
        owx, owy, owz = fw[3], fw[4], fw[5]
        contact_lookup(ctab, wy - yt, cout)
        roll_t, dz_t = cout[0], cout[1]
        crt, srt = math.cos(roll_t), math.sin(roll_t)
        zrel = wz - zt
        eax, eay, eaz = -wpsi, 1.0, wphi  # axle direction (small angles)
        # --- geometry, normal force and spin-free slip of every active candidate
        nc = 0
        for wi in range(2):
            sw = 1.0 if wi == 0 else -1.0
            for c in range(NS):
                base = 2 + 8 * (NS * wi + c)
                gap = cout[base]
                if math.isinf(gap):
                    continue
                r = cout[base + 1]
                dl = cout[base + 2]
                yw = cout[base + 3]
                # elastic approach (D8)
                cd, sd = math.cos(dl), math.sin(dl)
                pen = _approach(gap, cd, sd, sw, r, yw, zrel - dz_t, wphi - roll_t, crt, srt)
                if pen <= 0.0:
                    continue
                N, ae, be = hertz_contact_nb(cout[base + 6], cout[base + 7], pen, Es)
                # contact normal on the wheel (from rail into wheel), yawed (D10)
                n0y = -sw * sd
                nxv, nyv, nzv = -wpsi * n0y, n0y, cd
                # contact point relative to the wheelset centre (D9)
                rhx, rhy, rhz = -wpsi * yw, yw + wphi * r, -r + wphi * yw
                rcx, rcy, rcz = rhx, wy + rhy, r0 + wz + rhz
                # velocity of the wheel material point (absolute) without the
                # spin, and the spin's part per unit Omega, frame axes (D11)
                c1 = _cross(owx, owy, owz, rcx, rcy, rcz)
                c2 = _cross(vphi, 0.0, vpsi, rhx, rhy, rhz)
                c3 = _cross(eax, eay, eaz, rhx, rhy, rhz)
                # contact-plane axes (D12)
                t1x, t1y, t1z = _cross(eax, eay, eaz, nxv, nyv, nzv)
                tn = math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
                t1x, t1y, t1z = t1x / tn, t1y / tn, t1z / tn
                t2x, t2y, t2z = _cross(nxv, nyv, nzv, t1x, t1y, t1z)
                o = nc * CSW
                cs[o + 0], cs[o + 1], cs[o + 2], cs[o + 3] = N, ae, be, r
                cs[o + 4], cs[o + 5], cs[o + 6] = nxv, nyv, nzv
                cs[o + 7], cs[o + 8], cs[o + 9] = rhx, rhy, rhz
                cs[o + 10], cs[o + 11], cs[o + 12] = t1x, t1y, t1z
                cs[o + 13], cs[o + 14], cs[o + 15] = t2x, t2y, t2z
                cs[o + 16] = v + c1[0] + c2[0]
                cs[o + 17] = c1[1] + vy + c2[1] - vyt
                cs[o + 18] = c1[2] + vz + c2[2] - vzt
                cs[o + 19], cs[o + 20], cs[o + 21] = c3[0], c3[1], c3[2]
                cs[o + 22] = wi
                nc += 1
        Om = Om0
        if free_roll:
            # (D9a) quasi-static spin of an unbraked axle: sum_i f11_i xi_i r_i = 0
            # with xi_i = (A_i + Om B_i) / v linear in Om, f11_i = G a_i b_i C11_i
            swa = 0.0
            swb = 0.0
            for j in range(nc):
                o = j * CSW
                Ai = cs[o + 16] * cs[o + 10] + cs[o + 17] * cs[o + 11] + cs[o + 18] * cs[o + 12]
                Bi = cs[o + 19] * cs[o + 10] + cs[o + 20] * cs[o + 11] + cs[o + 21] * cs[o + 12]
                ae, be = cs[o + 1], cs[o + 2]
                c11 = kalker_coefficients_nb(ae / be, nu)[0]
                wgt = ae * be * c11 * cs[o + 3]          # f11_i r_i / G
                swa += wgt * Ai
                swb += wgt * Bi
            if swb < 0.0:
                Om = -swa / swb
        Wx, Wy, Wz = owx + vphi + Om * eax, owy + Om * eay, owz + vpsi + Om * eaz
        nbest0 = -1.0
        nbest1 = -1.0
        for j in range(nc):
            o = j * CSW
            N, ae, be = cs[o + 0], cs[o + 1], cs[o + 2]
            nxv, nyv, nzv = cs[o + 4], cs[o + 5], cs[o + 6]
            rhx, rhy, rhz = cs[o + 7], cs[o + 8], cs[o + 9]
            t1x, t1y, t1z = cs[o + 10], cs[o + 11], cs[o + 12]
            t2x, t2y, t2z = cs[o + 13], cs[o + 14], cs[o + 15]
            svx = cs[o + 16] + Om * cs[o + 19]
            svy = cs[o + 17] + Om * cs[o + 20]
            svz = cs[o + 18] + Om * cs[o + 21]
            wi = int(cs[o + 22])
            sw = 1.0 if wi == 0 else -1.0
            ib = AUX_W0 + NW * (2 * k + wi)
            xi = (svx * t1x + svy * t1y + svz * t1z) / v
            eta = (svx * t2x + svy * t2y + svz * t2z) / v
            spin = (Wx * nxv + Wy * nyv + Wz * nzv) / v
            Fx = 0.0
            Fy = 0.0
            Mz = 0.0
            if creep_on:
                Fx, Fy, Mz = fastsim(xi, eta, spin, ae, be, N, mu, G, nu, nx, ny)   # (D13)
            FX = N * nxv + Fx * t1x + Fy * t2x
            FY = N * nyv + Fx * t1y + Fy * t2y
            FZ = N * nzv + Fx * t1z + Fy * t2z
            mx, my, mz = _cross(rhx, rhy, rhz, FX, FY, FZ)
            oa = 6 + 8 * k
            acc[oa] += FX
            acc[oa + 1] += FY
            acc[oa + 2] += FZ
            acc[oa + 3] += mx + Mz * nxv
            acc[oa + 4] += my + Mz * nyv
            acc[oa + 5] += mz + Mz * nzv
            acc[22 + 2 * k] -= FY
            acc[23 + 2 * k] -= FZ
            aux[ib + W_Q] += FZ
            aux[ib + W_Y] += -sw * FY
            aux[ib + W_N] += N
            aux[ib + W_ACTIVE] += 1.0
            aux[ib + W_FX] += Fx        # creep forces: sum over the wheel's contacts
            aux[ib + W_FY] += Fy
            nb = nbest0 if wi == 0 else nbest1
            if N > nb:                  # creepages: of the most loaded contact
                if wi == 0:
                    nbest0 = N
                else:
                    nbest1 = N
                aux[ib + W_XI] = xi
                aux[ib + W_ETA] = eta
                aux[ib + W_SPIN] = spin
        wk[180 + k] = Om
    if not reuse:
        for i in range(20):
            cc[i] = acc[6 + i] - cc[i]

    # -------------------------------------------------- equations of motion
    # body (D1, D2)
    if free:
        for i in range(6):
            dydt[NQ + i] = 0.0
    else:
        a0x, a0y, a0z = fb[0], fb[1], fb[2]
        ox, oy, oz = fb[3], fb[4], fb[5]
        epx, epy, epz = fb[6], fb[7], fb[8]
        gx, gy, gz = fb[9], fb[10], fb[11]
        e1 = _cross(epx, epy, epz, rbx, rby, rbz)
        w1 = _cross(ox, oy, oz, rbx, rby, rbz)
        w2 = _cross(ox, oy, oz, w1[0], w1[1], w1[2])
        co = _cross(ox, oy, oz, uxb, uyb, uzb)
        trx = a0x + e1[0] + w2[0] + 2.0 * co[0]
        tr_y = a0y + e1[1] + w2[1] + 2.0 * co[1]
        trz = a0z + e1[2] + w2[2] + 2.0 * co[2]
        axr = acc[0] / mb + gx - trx
        ayr = acc[1] / mb + gy - tr_y
        azr = acc[2] / mb + gz - trz
        dydt[NQ + 0] = axr
        dydt[NQ + 1] = ayr
        dydt[NQ + 2] = azr
        Ix, Iy, Iz = p[P_IBX], p[P_IBY], p[P_IBZ]
        Wx, Wy, Wz = ox + wbx, oy + wby, oz + wbz
        gyx = Wy * Iz * Wz - Wz * Iy * Wy
        gyy = Wz * Ix * Wx - Wx * Iz * Wz
        gyz = Wx * Iy * Wy - Wy * Ix * Wx
        cw = _cross(ox, oy, oz, wbx, wby, wbz)
        dydt[NQ + 3] = (acc[3] - gyx) / Ix - epx - cw[0]
        dydt[NQ + 4] = (acc[4] - gyy) / Iy - epy - cw[1]
        dydt[NQ + 5] = (acc[5] - gyz) / Iz - epz - cw[2]
        aux[AUX_YDD] = ayr
        # specific force (a_abs - g), track-plane y and body-fixed y (D14)
        sfx = trx + axr - gx
        sfy = tr_y + ayr - gy
        sfz = trz + azr - gz
        aux[AUX_AFELT] = sfy
        aux[AUX_AFELT_BODY] = -thz * sfx + sfy + thx * sfz
    # wheelsets (D7)
    mw, Iwx, Iwy = p[P_MW], p[P_IWX], p[P_IWY]
    for k in range(2):
        qo = 6 + 4 * k
        fw = fw0 if k == 0 else fw1
        wy, wz = y[qo], y[qo + 1]
        wphi, wpsi = y[qo + 2], y[qo + 3]
        vy, vz, vphi, vpsi = y[NQ + qo], y[NQ + qo + 1], y[NQ + qo + 2], y[NQ + qo + 3]
        a0x, a0y, a0z = fw[0], fw[1], fw[2]
        ox, oy, oz = fw[3], fw[4], fw[5]
        epx, epy, epz = fw[6], fw[7], fw[8]
        gx, gy, gz = fw[9], fw[10], fw[11]
        rx, ry, rz = 0.0, wy, r0 + wz
        e1 = _cross(epx, epy, epz, rx, ry, rz)
        w1 = _cross(ox, oy, oz, rx, ry, rz)
        w2 = _cross(ox, oy, oz, w1[0], w1[1], w1[2])
        co = _cross(ox, oy, oz, 0.0, vy, vz)
        o = 6 + 8 * k
        dydt[NQ + qo] = acc[o + 1] / mw + gy - (a0y + e1[1] + w2[1] + 2.0 * co[1])
        dydt[NQ + qo + 1] = acc[o + 2] / mw + gz - (a0z + e1[2] + w2[2] + 2.0 * co[2])
        # rotation: axle frame omega_a = omega + (vphi, 0, vpsi); spin Om about e_a
        ax_, ay_, az_ = ox + vphi, oy, oz + vpsi
        eax, eay, eaz = -wpsi, 1.0, wphi
        gsx, gsy, gsz = _cross(ax_, ay_, az_, eax, eay, eaz)
        gyx = ay_ * az_ * (Iwx - Iwy)          # (omega_a x I omega_a)_x, Ix = Iz
        gyz = ax_ * ay_ * (Iwy - Iwx)
        cwx = oy * vpsi                       # (omega x theta_dot)_x
        cwz = -oy * vphi
        Omk = wk[180 + k]
        dydt[NQ + qo + 2] = (acc[o + 3] - gyx - Iwy * Omk * gsx) / Iwx - epx - cwx
        dydt[NQ + qo + 3] = (acc[o + 5] - gyz - Iwy * Omk * gsz) / Iwx - epz - cwz
    # track masses (D15)
    for k in range(2):
        to = 14 + 2 * k
        fw = fw0 if k == 0 else fw1
        yt, zt = y[to], y[to + 1]
        vyt, vzt = y[NQ + to], y[NQ + to + 1]
        a0y, a0z = fw[1], fw[2]
        ox, oy, oz = fw[3], fw[4], fw[5]
        epx, epy, epz = fw[6], fw[7], fw[8]
        gy, gz = fw[10], fw[11]
        e1 = _cross(epx, epy, epz, 0.0, yt, zt)
        w1 = _cross(ox, oy, oz, 0.0, yt, zt)
        w2 = _cross(ox, oy, oz, w1[0], w1[1], w1[2])
        co = _cross(ox, oy, oz, 0.0, vyt, vzt)
        fy = acc[22 + 2 * k] - p[P_KTY] * yt - p[P_CTY] * vyt
        fz = acc[23 + 2 * k] - p[P_KTZ] * zt - p[P_CTZ] * vzt
        dydt[NQ + to] = fy / p[P_MTY] + gy - (a0y + e1[1] + w2[1] + 2.0 * co[1])
        dydt[NQ + to + 1] = fz / p[P_MTZ] + gz - (a0z + e1[2] + w2[2] + 2.0 * co[2])
    for i in range(NY):
        if not math.isfinite(dydt[i]):
            ok = 1
    return ok
