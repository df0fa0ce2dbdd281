"""Vehicle-track model: parameters and the equations of relative motion.

A model of a 2-axle freight car on a flexible track (MODEL.md §1, its 18
degrees of freedom): car body (x, y, z, roll, pitch, yaw), two wheelsets (y,
z, roll, yaw, and the spin: the quasi-static free rolling of D9a, the nominal
v / r0, or with `wheelset.spin: dof` a degree of freedom of its own, 20 in
all) and two lumped track masses (lateral, vertical). Every body is described relative to its own track-based moving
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

State vector y (tcsim.state NY = 40): q (NQ = 20 positions) then u = dq/dt
(20), laid out by tcsim.state (body x, y, z, roll, pitch, yaw; per wheelset
y, z, roll, yaw; per track mass y, z; the two wheelsets' spin angles, whose
rates are the spin DOF and stay 0 unless `wheelset.spin: dof`); the outputs
`aux` likewise (tcsim.state AUX_*).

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
from .contact import (F_A, F_B, F_DELTA, F_GAP, F_R, F_YW, NCF, NS, OUT_DZ, OUT_ROLL, contact_lookup,
                      slot_offset)
from .creep import (CT_A, CT_B, CT_ETA, CT_FX, CT_FY, CT_L1, CT_L2, CT_L3, CT_MZ, CT_N, CT_PHI, CT_XI,
                    FASTSIM_WORK_ROWS, NCT, fastsim_batch, flexibilities, kalker_coefficients_nb)
from .hertz import contact_modulus, hertz_contact_nb
from .state import (SPIN0, W_TORQUE, AUX_ADYN, AUX_AFELT, AUX_AFELT_BODY, AUX_W0, AUX_YDD, B_PITCH, B_ROLL, B_X, B_Y, B_YAW, B_Z, BODY,
                    NAUX, NQ, NW, NY, TRK0, TRK_STRIDE, TRK_Y, TRK_Z, W_ACTIVE, W_ETA, W_FX, W_FY, W_N, W_Q,
                    W_SPIN, W_XI, W_Y, WS0, WS_ROLL, WS_STRIDE, WS_Y, WS_YAW, WS_Z)
from .track import (COL_A0X, COL_A0Y, COL_A0Z, COL_EX, COL_EY, COL_EZ, COL_GX, COL_GY, COL_GZ, COL_WX, COL_WY,
                    COL_WZ, GEO_D, GEO_R, GEO_STRIDE, NCOL, NGEO, interp_row)

__all__ = [
    "BodyParams", "WheelsetParams", "SuspensionParams", "BogieParams", "VehicleParams", "TrackParams",
    "P_TOPO", "TOPO_TWO_AXLE", "TOPO_BOGIE",
    "work_size", "WK_FLAG", "WK_SPIN", "pack_params", "accelerations", "approach", "wheelset_contacts", "contact_forces",
    "ConeContactTable",
    "P_V", "P_S0", "P_HCG", "P_R0",
]

# ---------------------------------------------------------------- parameters


def _check_params(where: str, obj, units: dict, positive=(), non_negative=(), finite=()) -> None:
    """ValueError naming the first bad field of a parameter set: `positive`
    fields must be finite and > 0, `non_negative` finite and >= 0 (a zero
    damping is physical, MODEL.md's c_x = 0), `finite` any finite number."""
    for names, ok, allowed in ((positive, lambda v: v > 0, "> 0"), (non_negative, lambda v: v >= 0, ">= 0"),
                               (finite, lambda v: True, "finite")):
        for nm in names:
            v = getattr(obj, nm)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not ok(v):
                rng = "a finite number" if allowed == "finite" else f"a finite number {allowed} {units[nm]}"
                raise ValueError(f"{where}.{nm} must be {rng}; got {v!r}")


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

    def __post_init__(self):
        _check_params("vehicle.body", self, {"mass": "kg", "I_roll": "kg m^2", "I_pitch": "kg m^2",
                                             "I_yaw": "kg m^2", "h_cg": "m"},
                      positive=("mass", "I_roll", "I_pitch", "I_yaw", "h_cg"))


#: spin models of the wheelsets (WheelsetParams.spin)
SPIN_MODELS = ("nominal", "free_rolling", "dof")


@dataclass(frozen=True)
class WheelsetParams:
    """Wheelset (both wheelsets alike).

    mass [kg]; I_roll [kg m^2] roll = yaw inertia; I_spin [kg m^2] about the
    axle. The nominal rolling radius r0 is taken from the contact table (its
    centred rolling radius), so that spin v / r0 is pure rolling there.
    spin: "nominal" - spin v / r0 (MODEL.md §1; a displaced wheelset then keeps
    a common longitudinal creepage 1 - r_mean / r0 on both wheels), or
    "free_rolling" - the spin (not a DOF) is the quasi-static value of
    an unbraked axle, zero net creep torque in Kalker's linear theory (D9a), or
    "dof" - the spin is a degree of freedom (tcsim.state SPIN0), driven by the
    creep torques about the axle with the inertia I_spin.
    """

    mass: float
    I_roll: float
    I_spin: float
    spin: str

    def __post_init__(self):
        _check_params("vehicle.wheelset", self, {"mass": "kg", "I_roll": "kg m^2", "I_spin": "kg m^2"},
                      positive=("mass", "I_roll", "I_spin"))
        if self.spin not in SPIN_MODELS:
            raise ValueError(f"wheelset.spin must be one of {list(SPIN_MODELS)}; got {self.spin!r}")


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

    def __post_init__(self):
        _check_params("vehicle.suspension", self, {"a": "m", "b_s": "m", "k_x": "N/m", "k_y": "N/m", "k_z": "N/m",
                                                   "c_x": "N s/m", "c_y": "N s/m", "c_z": "N s/m"},
                      positive=("a", "b_s", "k_x", "k_y", "k_z"), non_negative=("c_x", "c_y", "c_z"),
                      finite=("h_s",))


@dataclass(frozen=True)
class BogieParams:
    """Bogie frames and the secondary suspension (both bogies alike), for
    the topology "bogie" (tcsim.bogie; tcsim.state BOGIE).

    mass [kg]; I_roll, I_pitch, I_yaw [kg m^2] of a frame about its centre
    of mass; h_cg [m] frame centre of mass above rail top; a_b [m] semi
    bogie spacing (body centre to bogie centre). Secondary suspension, one
    spring + damper per side in x, y, z between the body and each frame:
    b_s [m] its lateral semi-spacing; h_top [m] body-side, h_bottom [m]
    frame-side attachment height above rail top (nominal); k_x, k_y, k_z
    [N/m], c_x, c_y, c_z [N s/m] per side; k_yaw [N m/rad], c_yaw
    [N m s/rad] the yaw stiffness and yaw damping between body and frame
    (0: none). The primary suspension (wheelset - frame) is
    VehicleParams.suspension with `a` the semi-wheelbase of the bogie and
    h_s the frame-side attachment height above the axle centre.
    """

    mass: float
    I_roll: float
    I_pitch: float
    I_yaw: float
    h_cg: float
    a_b: float
    b_s: float
    h_top: float
    h_bottom: float
    k_x: float
    k_y: float
    k_z: float
    c_x: float
    c_y: float
    c_z: float
    k_yaw: float
    c_yaw: float

    def __post_init__(self):
        units = {"mass": "kg", "I_roll": "kg m^2", "I_pitch": "kg m^2", "I_yaw": "kg m^2", "h_cg": "m", "a_b": "m",
                 "b_s": "m", "h_top": "m", "h_bottom": "m", "k_x": "N/m", "k_y": "N/m", "k_z": "N/m",
                 "c_x": "N s/m", "c_y": "N s/m", "c_z": "N s/m", "k_yaw": "N m/rad", "c_yaw": "N m s/rad"}
        _check_params("vehicle.bogie", self, units,
                      positive=("mass", "I_roll", "I_pitch", "I_yaw", "h_cg", "a_b", "b_s", "h_top", "h_bottom",
                                "k_x", "k_y", "k_z"),
                      non_negative=("c_x", "c_y", "c_z", "k_yaw", "c_yaw"))


@dataclass(frozen=True)
class VehicleParams:
    """The vehicle: the car body on two wheelsets (topology "two_axle",
    MODEL.md §4, set `hsfv1`, ASSUMED values), or with `bogie` given, the
    car body on two bogies of two wheelsets each (topology "bogie", e.g.
    set `cooperrider`)."""

    name: str
    body: BodyParams
    wheelset: WheelsetParams
    suspension: SuspensionParams
    bogie: BogieParams | None = None

    def __post_init__(self):
        if self.bogie is not None and not isinstance(self.bogie, BogieParams):
            raise ValueError(f"vehicle.bogie must be a BogieParams or absent; got {type(self.bogie).__name__}")
        if self.bogie is not None and not self.bogie.a_b > self.suspension.a:
            raise ValueError(f"vehicle.bogie.a_b ({self.bogie.a_b} m) must exceed the bogie's semi-wheelbase "
                             f"suspension.a ({self.suspension.a} m)")

    @property
    def topology(self) -> str:
        """"two_axle" or "bogie" (tcsim.state.TOPOLOGIES)."""
        return "two_axle" if self.bogie is None else "bogie"

    @property
    def reach(self) -> float:
        """Distance [m] of the outermost wheelset from the body centre."""
        return self.suspension.a + (0.0 if self.bogie is None else self.bogie.a_b)

    @property
    def n_wheelsets(self) -> int:
        return 2 if self.bogie is None else 4

    @property
    def total_mass(self) -> float:
        """Mass of the vehicle [kg]."""
        frames = 0.0 if self.bogie is None else 2.0 * self.bogie.mass
        return self.body.mass + frames + self.n_wheelsets * self.wheelset.mass

    def static_wheel_load(self, g: float = GRAVITY) -> float:
        """Nominal static wheel load [N]: (m_body / 4 + m_wheelset / 2) g
        (MODEL.md §4); with bogies (m_body / 8 + m_frame / 4 + m_wheelset / 2) g."""
        if self.bogie is not None:
            return (self.body.mass / 8.0 + self.bogie.mass / 4.0 + self.wheelset.mass / 2.0) * g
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

    def __post_init__(self):
        _check_params("track", self, {"m_y": "kg", "m_z": "kg", "k_y": "N/m", "k_z": "N/m", "c_y": "N s/m",
                                      "c_z": "N s/m"},
                      positive=("m_y", "m_z", "k_y", "k_z"), non_negative=("c_y", "c_z"))


# parameter vector layout (numba side)
(P_MB, P_IBX, P_IBY, P_IBZ, P_HCG, P_MW, P_IWX, P_IWY, P_R0, P_A, P_BS, P_HS,
 P_KX, P_KY, P_KZ, P_CX, P_CY, P_CZ, P_MTY, P_MTZ, P_KTY, P_CTY, P_KTZ, P_CTZ,
 P_V, P_MU, P_G, P_NU, P_ESTAR, P_NX, P_NY, P_FREE, P_FREELOAD, P_CREEP, P_S0, P_SPIN, P_TOPO) = range(37)
NP = 37
# topology "bogie" (tcsim.bogie): the same slots (suspension: the primary), then the frames and the
# secondary suspension (BogieParams)
(P_MF, P_IFX, P_IFY, P_IFZ, P_HF, P_AB, P_B2, P_H2T, P_H2B, P_K2X, P_K2Y, P_K2Z, P_C2X, P_C2Y, P_C2Z,
 P_K2YAW, P_C2YAW) = range(NP, NP + 17)
NP_BOGIE = NP + 17
#: P_TOPO values
TOPO_TWO_AXLE, TOPO_BOGIE = 0, 1


def pack_params(vehicle: VehicleParams, track: TrackParams, *, v: float, r0: float,
                mu: float, G: float, nu: float, nx: int, ny: int, free_wheelset: bool = False,
                free_load: float = 0.0, creep: bool = True, s_start: float = 0.0) -> np.ndarray:
    """Flat float64 parameter vector for the numba right-hand side.

    v [m/s] speed; r0 [m] nominal rolling radius (spin v / r0); mu [-]
    friction coefficient, G [Pa] shear modulus, nu [-] Poisson's ratio of
    wheel and rail (from the contact parameters, tcsim/params/contact);
    free_wheelset: body frozen, suspension replaced by a constant vertical
    load `free_load` [N] per wheelset (MODEL.md §6 checks 8, 9);
    creep: False switches tangential forces off (static problem);
    s_start [m] arc length of the body frame at t = 0.
    """
    b, w, s = vehicle.body, vehicle.wheelset, vehicle.suspension
    bg = vehicle.bogie
    p = np.zeros(NP if bg is None else NP_BOGIE)
    if bg is not None:
        if free_wheelset:
            raise ValueError("free_wheelset (body frozen, constant wheelset loads) is defined for the two-axle "
                             "topology only; vehicle has bogies")
        p[P_TOPO] = TOPO_BOGIE
        p[P_MF], p[P_IFX], p[P_IFY], p[P_IFZ], p[P_HF] = bg.mass, bg.I_roll, bg.I_pitch, bg.I_yaw, bg.h_cg
        p[P_AB], p[P_B2], p[P_H2T], p[P_H2B] = bg.a_b, bg.b_s, bg.h_top, bg.h_bottom
        p[P_K2X], p[P_K2Y], p[P_K2Z], p[P_C2X], p[P_C2Y], p[P_C2Z] = bg.k_x, bg.k_y, bg.k_z, bg.c_x, bg.c_y, bg.c_z
        p[P_K2YAW], p[P_C2YAW] = bg.k_yaw, bg.c_yaw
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
    p[P_SPIN] = float(SPIN_MODELS.index(w.spin))
    for nm, val in (("body.mass", b.mass), ("wheelset.mass", w.mass), ("track.m_y", track.m_y),
                    ("track.m_z", track.m_z), ("r0", r0)):
        if not val > 0:
            raise ValueError(f"{nm} must be > 0; got {val!r}")
    return p


# force accumulators (in acc = wk[WK_ACC:WK_ACC + NACC])
ACC_BF = 0                       # body force (3), body-frame axes [N]
ACC_BM = 3                       # body moment about its centre of mass (3) [N m]
ACC_WS0 = 6                      # wheelset k: force (3) then moment (3) at ACC_WS0 + ACC_WS_STRIDE k [N, N m]
ACC_WS_STRIDE = 8
ACC_TRK0 = 22                    # track mass k: Fy, Fz at ACC_TRK0 + 2 k [N]
NACC = 26
NCC = NACC - ACC_WS0             # accumulators the contact forces add to (wheelsets and track masses)

# ------------------------------------------------------------ work array
# The work array `wk` of `accelerations` (allocated once by the caller): the
# packed contact table's layout is tcsim.contact's, the state's and the
# outputs' tcsim.state's; this is the scratch layout of the right-hand side.
WK_FB = 0                        # frame-table row at the body frame (NCOL values, tcsim.track COL_*)
WK_FW0 = WK_FB + NCOL            # ... at the leading wheelset's frame
WK_FW1 = WK_FW0 + NCOL           # ... at the trailing wheelset's frame
WK_GEO = WK_FW1 + NCOL           # geometry-table row (NGEO, tcsim.track GEO_*)
WK_COUT = WK_GEO + NGEO          # contact-table look-up (NCF, tcsim.contact)
WK_ACC = WK_COUT + NCF           # force accumulators (NACC, ACC_* below)
WK_SPIN = WK_ACC + NACC            # spin Omega of each wheelset relative to its frame [rad/s] (2)
WK_TSPIN = WK_SPIN + 2           # torque of the contact forces about each axle [N m] (2)
NCMAX = 4 * NS                   # most active contacts: two wheelsets, two wheels, NS candidates each
WK_CS = WK_TSPIN + 2             # scratch of the active contacts of both wheelsets (NCMAX contacts x CSW)
CSW = 24                         # values per active contact (CS_* below)
WK_CT = WK_CS + NCMAX * CSW      # their FASTSIM inputs and results (tcsim.creep NCT rows x NCMAX contacts)
WK_CC = WK_CT + NCT * NCMAX      # contact contributions to acc[ACC_WS0:NACC] of the last full evaluation
WK_FLAG = WK_CC + NCC            # 1: reuse them (a state change that leaves the contacts alone, e.g. body DOFs)
WK_FSW = WK_FLAG + 1             # FASTSIM's strips (tcsim.creep FASTSIM_WORK_ROWS rows x NCMAX ny), to the end:
                                 # the work array's length depends on the grid, `work_size`


# the bogie topology's accumulators and work array (tcsim.bogie.accelerations_bogie), the same pieces for its
# seven frames (body, two bogie frames, four wheelsets) and four wheelsets
BACC_BF = 0                      # body force (3), moment (3)
BACC_FR0 = 6                     # bogie frame f: force (3), moment (3) at BACC_FR0 + 6 f
BACC_WS0 = 18                    # wheelset k: force (3), moment (3) at BACC_WS0 + 6 k
BACC_WS_STRIDE = 6
BACC_TRK0 = 42                   # track mass k: Fy, Fz at BACC_TRK0 + 2 k
BNACC = 50
BNCC = BNACC - BACC_WS0          # accumulators the contact forces add to
BNCMAX = 8 * NS                  # most active contacts: four wheelsets
BWK_FR = 0                       # frame-table rows: body, frame 0, frame 1, wheelsets 0-3 (7 NCOL)
BWK_GEO = BWK_FR + 7 * NCOL      # geometry rows (2 NGEO each: frames in the body frame, wheelsets in their bogie
                                 # frame's): at s, s + a_b, s - a_b
BWK_COUT = BWK_GEO + 6 * NGEO
BWK_ACC = BWK_COUT + NCF
BWK_SPIN = BWK_ACC + BNACC       # spin Omega of each wheelset (4)
BWK_TSPIN = BWK_SPIN + 4         # torque of the contact forces about each axle (4)
BWK_CS = BWK_TSPIN + 4
BWK_CT = BWK_CS + BNCMAX * CSW
BWK_CC = BWK_CT + NCT * BNCMAX
BWK_FLAG = BWK_CC + BNCC         # == WK_FLAG's role: reuse the contact forces (also read by the integrator)
BWK_FSW = BWK_FLAG + 1


@njit(cache=True, error_model="numpy", _nrt=False)
def work_size(p):
    """Length of the work array of the right-hand side for the parameters p
    (`pack_params`; the strips of its FASTSIM grid), either topology."""
    if p[P_TOPO] > 0.5:
        return BWK_FSW + FASTSIM_WORK_ROWS * BNCMAX * int(p[P_NY])
    return WK_FSW + FASTSIM_WORK_ROWS * NCMAX * int(p[P_NY])


@njit(cache=True, error_model="numpy", _nrt=False)
def flag_index(p):
    """Index of the work array's reuse flag (WK_FLAG of either topology)."""
    if p[P_TOPO] > 0.5:
        return BWK_FLAG
    return WK_FLAG


# per active contact (cs[o + CS_*], o = contact number x CSW)
CS_N, CS_A, CS_B, CS_R = 0, 1, 2, 3   # normal force [N], semi-axes a, b [m], rolling radius [m]
CS_NRM = 4                       # contact normal on the wheel (3)
CS_RH = 7                        # contact point relative to the wheelset centre (3) [m]
CS_T1 = 10                       # contact-plane longitudinal axis (3)
CS_T2 = 13                       # contact-plane lateral axis (3)
CS_VS = 16                       # slip velocity without the spin (3) [m/s]
CS_VOM = 19                      # slip velocity per unit spin Omega (3) [m]
CS_WHEEL = 22                    # wheel: 0 left, 1 right
CS_K = 23                        # wheelset: 0 leading, 1 trailing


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


# ------------------------------------------------------- right-hand side
@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def _cross(ax, ay, az, bx, by, bz):
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def approach(gap, cd, sd, sw, r, yw, dzc, dphi, cr, sr):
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


@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def candidate_reach(r, yw, dzc, dphi, cr, sr):
    """A bound of how far the wheelset's deviation from the rigid pose (`approach`'s arguments) can close a
    candidate's gap at any contact angle: (|dz_p| + |dy_c|) (1 + 1e-9), the factor a margin far above the
    rounding of `approach`; a gap beyond it leaves pen < 0 (nan: no bound, the candidate is evaluated)."""
    dyc = dphi * (r * cr - yw * sr)
    dzp = dzc + dphi * (yw * cr + r * sr)
    return (abs(dzp) + abs(dyc)) * (1.0 + 1e-9)


# The contacts of one wheelset (D8-D12, D9a/D9b), shared by both topologies' right-hand sides (inlined into
# each, so that each keeps its locals in registers and its arithmetic, to the last bit, as written here).
# Why `wheelset_contacts` is one long function: it is the inner loop of the right-hand side over a
# wheelset's candidate contacts; split further, its numba-inlined parts would pass a dozen scratch arrays
# and lose the bit-identity of the two-axle car's results to the reordering.
@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def wheelset_contacts(k, y, nq, qo, to, ispin, fw, ctab, cout, cs, ct, nc, v, r0, Es, G, nu, Om0, creep_on,
                      free_roll, spin_dof):
    """The active contacts of wheelset k: its DOFs from y[qo] (velocities y[nq + qo]), its track mass's
    from y[to], its spin rate y[ispin] (a spin DOF), its moving frame's row fw. The rigid look-up in
    ctab (into cout), every active candidate's elastic approach, Hertz normal force and semi-axes, normal,
    contact point, contact-plane axes and spin-free slip (appended to cs from contact number nc on),
    FASTSIM's flexibilities and the creepages (ct), the wheelset's spin Omega (the spin DOF, the
    quasi-static free-rolling spin or v / r0). Returns (the contact count after them, Omega)."""
    wy, wz, wphi, wpsi = y[qo + WS_Y], y[qo + WS_Z], y[qo + WS_ROLL], y[qo + WS_YAW]
    vy, vz = y[nq + qo + WS_Y], y[nq + qo + WS_Z]
    vphi, vpsi = y[nq + qo + WS_ROLL], y[nq + qo + WS_YAW]
    yt, zt = y[to + TRK_Y], y[to + TRK_Z]
    vyt, vzt = y[nq + to + TRK_Y], y[nq + to + TRK_Z]
    owx, owy, owz = fw[COL_WX], fw[COL_WY], fw[COL_WZ]
    contact_lookup(ctab, wy - yt, cout)
    roll_t, dz_t = cout[OUT_ROLL], cout[OUT_DZ]
    crt, srt = math.cos(roll_t), math.sin(roll_t)
    zrel = wz - zt
    eax, eay, eaz = -wpsi, 1.0, wphi  # axle direction (small angles)
    # --- geometry, normal force and spin-free slip of every active candidate
    nc0 = nc
    for wi in range(2):
        sw = 1.0 if wi == 0 else -1.0
        for c in range(NS):
            base = slot_offset(wi, c)
            gap = cout[base + F_GAP]
            if math.isinf(gap):
                continue
            r = cout[base + F_R]
            dl = cout[base + F_DELTA]
            yw = cout[base + F_YW]
            # elastic approach (D8); a candidate whose gap exceeds |dz_p| + |dy_c| (`approach`) has pen < 0 at any
            # contact angle: skipped before its cos / sin (the same candidates stay, bit for bit)
            if gap > candidate_reach(r, yw, zrel - dz_t, wphi - roll_t, crt, srt):
                continue
            cd, sd = math.cos(dl), math.sin(dl)
            pen = approach(gap, cd, sd, sw, r, yw, zrel - dz_t, wphi - roll_t, crt, srt)
            if pen <= 0.0:
                continue
            N, ae, be = hertz_contact_nb(cout[base + F_A], cout[base + F_B], pen, Es)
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
            cs[o + CS_N], cs[o + CS_A], cs[o + CS_B], cs[o + CS_R] = N, ae, be, r
            cs[o + CS_NRM], cs[o + CS_NRM + 1], cs[o + CS_NRM + 2] = nxv, nyv, nzv
            cs[o + CS_RH], cs[o + CS_RH + 1], cs[o + CS_RH + 2] = rhx, rhy, rhz
            cs[o + CS_T1], cs[o + CS_T1 + 1], cs[o + CS_T1 + 2] = t1x, t1y, t1z
            cs[o + CS_T2], cs[o + CS_T2 + 1], cs[o + CS_T2 + 2] = t2x, t2y, t2z
            cs[o + CS_VS] = v + c1[0] + c2[0]
            cs[o + CS_VS + 1] = c1[1] + vy + c2[1] - vyt
            cs[o + CS_VS + 2] = c1[2] + vz + c2[2] - vzt
            cs[o + CS_VOM], cs[o + CS_VOM + 1], cs[o + CS_VOM + 2] = c3[0], c3[1], c3[2]
            cs[o + CS_WHEEL] = wi
            cs[o + CS_K] = k
            nc += 1
    # --- Kalker's coefficients (FASTSIM's flexibilities, the free-rolling spin's weights)
    Om = Om0 + y[ispin] if spin_dof else Om0
    swa = 0.0
    swb = 0.0
    for j in range(nc0, nc):
        if not (creep_on or free_roll):
            break
        o = j * CSW
        ae, be = cs[o + CS_A], cs[o + CS_B]
        C11, C22, C23 = kalker_coefficients_nb(ae / be, nu)
        ct[CT_L1, j], ct[CT_L2, j], ct[CT_L3, j] = flexibilities(ae, be, G, C11, C22, C23)
        if free_roll:
            # (D9a) quasi-static spin of an unbraked axle: sum_i f11_i xi_i r_i = 0
            # with xi_i = (A_i + Om B_i) / v linear in Om, f11_i = G a_i b_i C11_i
            Ai = (cs[o + CS_VS] * cs[o + CS_T1] + cs[o + CS_VS + 1] * cs[o + CS_T1 + 1]
                  + cs[o + CS_VS + 2] * cs[o + CS_T1 + 2])
            Bi = (cs[o + CS_VOM] * cs[o + CS_T1] + cs[o + CS_VOM + 1] * cs[o + CS_T1 + 1]
                  + cs[o + CS_VOM + 2] * cs[o + CS_T1 + 2])
            wgt = ae * be * C11 * cs[o + CS_R]          # f11_i r_i / G
            swa += wgt * Ai
            swb += wgt * Bi
    if free_roll and swb < 0.0:
        Om = -swa / swb
    # --- creepages (D12)
    Wx, Wy, Wz = owx + vphi + Om * eax, owy + Om * eay, owz + vpsi + Om * eaz
    for j in range(nc0, nc):
        o = j * CSW
        nxv, nyv, nzv = cs[o + CS_NRM], cs[o + CS_NRM + 1], cs[o + CS_NRM + 2]
        svx = cs[o + CS_VS] + Om * cs[o + CS_VOM]
        svy = cs[o + CS_VS + 1] + Om * cs[o + CS_VOM + 1]
        svz = cs[o + CS_VS + 2] + Om * cs[o + CS_VOM + 2]
        ct[CT_XI, j] = (svx * cs[o + CS_T1] + svy * cs[o + CS_T1 + 1] + svz * cs[o + CS_T1 + 2]) / v
        ct[CT_ETA, j] = (svx * cs[o + CS_T2] + svy * cs[o + CS_T2 + 1] + svz * cs[o + CS_T2 + 2]) / v
        ct[CT_PHI, j] = (Wx * nxv + Wy * nyv + Wz * nzv) / v
        ct[CT_A, j], ct[CT_B, j], ct[CT_N, j] = cs[o + CS_A], cs[o + CS_B], cs[o + CS_N]
    return nc, Om


# The contact forces on the wheelsets and the track masses and the per-wheel outputs (D13), shared by both
# topologies' right-hand sides (inlined, as `wheelset_contacts`).
@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def contact_forces(nc, y, ws0, cs, ct, creep_on, acc, aws0, aws_stride, atrk0, aux, wk, tspin0):
    """Add the forces and moments of the nc active contacts (cs, their creep forces in ct when creep_on)
    to wheelset k's accumulators acc[aws0 + aws_stride k:][:6] and its track mass's acc[atrk0 + 2 k:][:2],
    their torque about the axle to wk[tspin0 + k], and the per-wheel outputs (tcsim.state W_*: Q, Y, N,
    the number of active contacts, the creep forces and their torque summed over the wheel's contacts, the
    creepages of its most loaded contact) to aux; wheelset k's DOFs start at y[ws0 + WS_STRIDE k]."""
    nbest0 = -1.0
    nbest1 = -1.0
    for j in range(nc):
        o = j * CSW
        k = int(cs[o + CS_K])
        if j > 0 and k != int(cs[o - CSW + CS_K]):
            nbest0 = -1.0               # the trailing wheelset's first contact
            nbest1 = -1.0
        N = cs[o + CS_N]
        nxv, nyv, nzv = cs[o + CS_NRM], cs[o + CS_NRM + 1], cs[o + CS_NRM + 2]
        rhx, rhy, rhz = cs[o + CS_RH], cs[o + CS_RH + 1], cs[o + CS_RH + 2]
        t1x, t1y, t1z = cs[o + CS_T1], cs[o + CS_T1 + 1], cs[o + CS_T1 + 2]
        t2x, t2y, t2z = cs[o + CS_T2], cs[o + CS_T2 + 1], cs[o + CS_T2 + 2]
        wpsi, wphi = y[ws0 + WS_STRIDE * k + WS_YAW], y[ws0 + WS_STRIDE * k + WS_ROLL]
        eax, eay, eaz = -wpsi, 1.0, wphi  # axle direction (small angles)
        wi = int(cs[o + CS_WHEEL])
        sw = 1.0 if wi == 0 else -1.0
        ib = AUX_W0 + NW * (2 * k + wi)
        aw = aws0 + aws_stride * k
        Fx = 0.0
        Fy = 0.0
        Mz = 0.0
        if creep_on:
            Fx, Fy, Mz = ct[CT_FX, j], ct[CT_FY, j], ct[CT_MZ, j]
        FX = N * nxv + Fx * t1x + Fy * t2x
        FY = N * nyv + Fx * t1y + Fy * t2y
        FZ = N * nzv + Fx * t1z + Fy * t2z
        mx, my, mz = _cross(rhx, rhy, rhz, FX, FY, FZ)
        acc[aw] += FX
        acc[aw + 1] += FY
        acc[aw + 2] += FZ
        acc[aw + 3] += mx + Mz * nxv
        acc[aw + 4] += my + Mz * nyv
        acc[aw + 5] += mz + Mz * nzv
        acc[atrk0 + 2 * k] -= FY
        acc[atrk0 + 2 * k + 1] -= FZ
        aux[ib + W_Q] += FZ
        aux[ib + W_Y] += -sw * FY
        aux[ib + W_N] += N
        aux[ib + W_ACTIVE] += 1.0
        aux[ib + W_FX] += Fx        # creep forces: sum over the wheel's contacts
        aux[ib + W_FY] += Fy
        # torque about the axle e_a of the creep forces (and of all the contact forces)
        cmx, cmy, cmz = _cross(rhx, rhy, rhz, Fx * t1x + Fy * t2x, Fx * t1y + Fy * t2y, Fx * t1z + Fy * t2z)
        aux[ib + W_TORQUE] += (cmx + Mz * nxv) * eax + (cmy + Mz * nyv) * eay + (cmz + Mz * nzv) * eaz
        wk[tspin0 + k] += (mx + Mz * nxv) * eax + (my + Mz * nyv) * eay + (mz + Mz * nzv) * eaz
        nb = nbest0 if wi == 0 else nbest1
        if N > nb:                  # creepages: of the most loaded contact
            if wi == 0:
                nbest0 = N
            else:
                nbest1 = N
            aux[ib + W_XI] = ct[CT_XI, j]
            aux[ib + W_ETA] = ct[CT_ETA, j]
            aux[ib + W_SPIN] = ct[CT_PHI, j]


# Why `accelerations` is one long function: it is the model's hot loop (a few
# microseconds a call, millions of calls per optimisation). Its parts share
# dozens of local scalars (frame rows, relative poses, contact scratch), and
# numba keeps them in registers only inside one function; every index into
# the state, the outputs, the tables and the work array goes through the
# named layouts of tcsim.state, tcsim.track, tcsim.contact and this module.
@njit(cache=True, error_model="numpy", _nrt=False)
def accelerations(t, y, p, fdata, fs0, fds, gdata, ctab, dydt, aux, wk):
    """Right-hand side dy/dt of the NY = 40 first-order equations (allocation free).

    Parameters
    ----------
    t : time [s]; the body frame is at s = s_start + v t.
    y : state (NY,) (tcsim.state).
    p : parameters from `pack_params`.
    fdata, fs0, fds : FrameTable data, s0 [m], ds [m].
    gdata : `tcsim.track.geometry_table` on the same grid.
    ctab : `tcsim.contact.pack_contact` array.
    dydt : output (NY,).
    aux : output (NAUX,) (tcsim.state AUX_*): body relative and felt
        accelerations, per-wheel Q, Y [N], creepages (of the wheel's most
        loaded contact), creep forces Fx, Fy [N] (contact-plane, summed over
        the wheel's contacts), total normal force [N], number of active contacts.
    wk : work array (>= `work_size`(p),).

    Returns 0 (ok) or 1 (a non-finite value met).
    """
    if wk.shape[0] < work_size(p):
        raise ValueError("accelerations: the work array is shorter than work_size(p)")
    v = p[P_V]
    a = p[P_A]
    sb = p[P_S0] + v * t
    fb = wk[WK_FB:WK_FB + NCOL]
    fw0 = wk[WK_FW0:WK_FW0 + NCOL]
    fw1 = wk[WK_FW1:WK_FW1 + NCOL]
    geo = wk[WK_GEO:WK_GEO + NGEO]
    cout = wk[WK_COUT:WK_COUT + NCF]
    acc = wk[WK_ACC:WK_ACC + NACC]
    for i in range(NACC):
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
    xb, yb, zb = y[B_X], y[B_Y], y[B_Z]
    thx, thy, thz = y[B_ROLL], y[B_PITCH], y[B_YAW]
    uxb, uyb, uzb = y[NQ + B_X], y[NQ + B_Y], y[NQ + B_Z]
    wbx, wby, wbz = y[NQ + B_ROLL], y[NQ + B_PITCH], y[NQ + B_YAW]
    rbx, rby, rbz = xb, yb, hcg + zb
    # ---------------------------------------------------- suspension (D4-D6)
    for k in range(2):
        ak = a if k == 0 else -a
        qo = WS0 + WS_STRIDE * k
        wy, wz, wphi, wpsi = y[qo + WS_Y], y[qo + WS_Z], y[qo + WS_ROLL], y[qo + WS_YAW]
        vy, vz = y[NQ + qo + WS_Y], y[NQ + qo + WS_Z]
        vphi, vpsi = y[NQ + qo + WS_ROLL], y[NQ + qo + WS_YAW]
        gk = GEO_STRIDE * k
        dx, dy_, dz = geo[gk + GEO_D], geo[gk + GEO_D + 1], geo[gk + GEO_D + 2]
        gr = gk + GEO_R
        R00, R01, R02 = geo[gr], geo[gr + 1], geo[gr + 2]
        R10, R11, R12 = geo[gr + 3], geo[gr + 4], geo[gr + 5]
        R20, R21, R22 = geo[gr + 6], geo[gr + 7], geo[gr + 8]
        fw = fw0 if k == 0 else fw1
        # frame angular velocities (own axes)
        obx, oby, obz = fb[COL_WX], fb[COL_WY], fb[COL_WZ]
        owx, owy, owz = fw[COL_WX], fw[COL_WY], fw[COL_WZ]
        # relative angular velocity of ws frame w.r.t. body frame, body axes (D3)
        orx = R00 * owx + R01 * owy + R02 * owz - obx
        ory = R10 * owx + R11 * owy + R12 * owz - oby
        orz = R20 * owx + R21 * owy + R22 * owz - obz
        # velocity of the ws frame origin relative to the body frame (D3)
        cx_, cy_, cz_ = _cross(obx, oby, obz, dx, dy_, dz)
        ddx = v * R00 - v - cx_
        ddy = v * R10 - cy_
        ddz = v * R20 - cz_
        aw = ACC_WS0 + ACC_WS_STRIDE * k
        for j in range(2):
            sg = 1.0 if j == 0 else -1.0
            if free:
                # constant vertical load at the axle box, wheelset axes
                fzw = -0.5 * p[P_FREELOAD]
                rwx, rwy, rwz = -wpsi * sg * bs, sg * bs, wphi * sg * bs
                mx, my, mz = _cross(rwx, rwy, rwz, 0.0, 0.0, fzw)
                acc[aw + 2] += fzw
                acc[aw + 3] += mx
                acc[aw + 5] += mz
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
            acc[ACC_BF] += Fx
            acc[ACC_BF + 1] += Fy
            acc[ACC_BF + 2] += Fz
            mx, my, mz = _cross(lbx, lby, lbz, Fx, Fy, Fz)
            acc[ACC_BM] += mx
            acc[ACC_BM + 1] += my
            acc[ACC_BM + 2] += mz
            # reaction on the wheelset, wheelset axes: -R^T F (D6), acting at the
            # body attachment B (its exact reaction, force and moment: the element
            # carries the couple (B - W) x F of its ends h_s apart to the axle box)
            gx = -(R00 * Fx + R10 * Fy + R20 * Fz)
            gy = -(R01 * Fx + R11 * Fy + R21 * Fz)
            gz = -(R02 * Fx + R12 * Fy + R22 * Fz)
            acc[aw] += gx
            acc[aw + 1] += gy
            acc[aw + 2] += gz
            Ex, Ey, Ez = Dx, Dy, Dz + hs                   # B - W, body-frame axes
            lwx += R00 * Ex + R10 * Ey + R20 * Ez          # lever of B from the wheelset centre, wheelset axes
            lwy += R01 * Ex + R11 * Ey + R21 * Ez
            lwz += R02 * Ex + R12 * Ey + R22 * Ez
            mx, my, mz = _cross(lwx, lwy, lwz, gx, gy, gz)
            acc[aw + 3] += mx
            acc[aw + 4] += my
            acc[aw + 5] += mz

    # ------------------------------------------------ wheel-rail contact (D8-D13)
    mu, G, nu, Es = p[P_MU], p[P_G], p[P_NU], p[P_ESTAR]
    nx, ny = int(p[P_NX]), int(p[P_NY])
    creep_on = p[P_CREEP] > 0.5
    Om0 = v / r0  # prescribed spin relative to the frame (D9)
    free_roll = 0.5 < p[P_SPIN] < 1.5
    spin_dof = p[P_SPIN] > 1.5
    cs = wk[WK_CS:WK_CS + NCMAX * CSW]    # the active contacts of both wheelsets
    ct = wk[WK_CT:WK_CT + NCT * NCMAX].reshape((NCT, NCMAX))   # their FASTSIM inputs and forces
    cc = wk[WK_CC:WK_CC + NCC]
    reuse = wk[WK_FLAG] > 0.5
    ok = 0
    if reuse:
        # the contact forces depend on the wheelset and track states and t
        # only: the caller changed none of them since the last full call
        for i in range(NCC):
            acc[ACC_WS0 + i] += cc[i]
    else:
        for i in range(NCC):
            cc[i] = acc[ACC_WS0 + i]
    nc = np.int64(0)                        # active contacts so far, leading wheelset first (np.int64:
                                            # a literal 0 would compile fastsim_batch a second time)
    for k in range(2):
        if reuse:
            break
        fw = fw0 if k == 0 else fw1
        nc, Om = wheelset_contacts(k, y, NQ, WS0 + WS_STRIDE * k, TRK0 + TRK_STRIDE * k, NQ + SPIN0 + k, fw,
                                   ctab, cout, cs, ct, nc, v, r0, Es, G, nu, Om0, creep_on, free_roll,
                                   spin_dof)
        wk[WK_SPIN + k] = Om
    # --- creep forces of every contact in one FASTSIM call (D13)
    if creep_on and not reuse:
        ncol = NCMAX * ny
        strips = wk[WK_FSW:WK_FSW + FASTSIM_WORK_ROWS * ncol].reshape((FASTSIM_WORK_ROWS, ncol))
        fastsim_batch(ct, nc, mu, nx, ny, strips)
    # --- the contact forces on the wheelsets and the track masses
    if not reuse:
        wk[WK_TSPIN] = 0.0              # (a reused evaluation keeps the last full one's)
        wk[WK_TSPIN + 1] = 0.0
    contact_forces(nc, y, WS0, cs, ct, creep_on, acc, ACC_WS0, ACC_WS_STRIDE, ACC_TRK0, aux, wk, WK_TSPIN)
    if not reuse:
        for i in range(NCC):
            cc[i] = acc[ACC_WS0 + i] - cc[i]

    # -------------------------------------------------- equations of motion
    # body (D1, D2)
    if free:
        for i in range(6):
            dydt[NQ + BODY + i] = 0.0
    else:
        a0x, a0y, a0z = fb[COL_A0X], fb[COL_A0Y], fb[COL_A0Z]
        ox, oy, oz = fb[COL_WX], fb[COL_WY], fb[COL_WZ]
        epx, epy, epz = fb[COL_EX], fb[COL_EY], fb[COL_EZ]
        gx, gy, gz = fb[COL_GX], fb[COL_GY], fb[COL_GZ]
        e1 = _cross(epx, epy, epz, rbx, rby, rbz)
        w1 = _cross(ox, oy, oz, rbx, rby, rbz)
        w2 = _cross(ox, oy, oz, w1[0], w1[1], w1[2])
        co = _cross(ox, oy, oz, uxb, uyb, uzb)
        trx = a0x + e1[0] + w2[0] + 2.0 * co[0]
        tr_y = a0y + e1[1] + w2[1] + 2.0 * co[1]
        trz = a0z + e1[2] + w2[2] + 2.0 * co[2]
        axr = acc[ACC_BF] / mb + gx - trx
        ayr = acc[ACC_BF + 1] / mb + gy - tr_y
        azr = acc[ACC_BF + 2] / mb + gz - trz
        dydt[NQ + B_X] = axr
        dydt[NQ + B_Y] = ayr
        dydt[NQ + B_Z] = azr
        Ix, Iy, Iz = p[P_IBX], p[P_IBY], p[P_IBZ]
        Wx, Wy, Wz = ox + wbx, oy + wby, oz + wbz
        gyx = Wy * Iz * Wz - Wz * Iy * Wy
        gyy = Wz * Ix * Wx - Wx * Iz * Wz
        gyz = Wx * Iy * Wy - Wy * Ix * Wx
        cw = _cross(ox, oy, oz, wbx, wby, wbz)
        dydt[NQ + B_ROLL] = (acc[ACC_BM] - gyx) / Ix - epx - cw[0]
        dydt[NQ + B_PITCH] = (acc[ACC_BM + 1] - gyy) / Iy - epy - cw[1]
        dydt[NQ + B_YAW] = (acc[ACC_BM + 2] - gyz) / Iz - epz - cw[2]
        aux[AUX_YDD] = ayr
        # specific force (a_abs - g), track-plane y and body-fixed y (D14)
        sfx = trx + axr - gx
        sfy = tr_y + ayr - gy
        sfz = trz + azr - gz
        aux[AUX_AFELT] = sfy
        aux[AUX_AFELT_BODY] = -thz * sfx + sfy + thx * sfz
        # its dynamic part (QF1d, tcsim.quality): minus the quasi-static specific force a0_y - g_y of the
        # body frame's origin (= v^2 kappa cos(gamma) - g sin(gamma) up to the track pitch, D14a)
        aux[AUX_ADYN] = sfy - (a0y - gy)
    # wheelsets (D7)
    mw, Iwx, Iwy = p[P_MW], p[P_IWX], p[P_IWY]
    for k in range(2):
        qo = WS0 + WS_STRIDE * k
        fw = fw0 if k == 0 else fw1
        wy, wz = y[qo + WS_Y], y[qo + WS_Z]
        wphi, wpsi = y[qo + WS_ROLL], y[qo + WS_YAW]
        vy, vz = y[NQ + qo + WS_Y], y[NQ + qo + WS_Z]
        vphi, vpsi = y[NQ + qo + WS_ROLL], y[NQ + qo + WS_YAW]
        a0x, a0y, a0z = fw[COL_A0X], fw[COL_A0Y], fw[COL_A0Z]
        ox, oy, oz = fw[COL_WX], fw[COL_WY], fw[COL_WZ]
        epx, epy, epz = fw[COL_EX], fw[COL_EY], fw[COL_EZ]
        gx, gy, gz = fw[COL_GX], fw[COL_GY], fw[COL_GZ]
        rx, ry, rz = 0.0, wy, r0 + wz
        e1 = _cross(epx, epy, epz, rx, ry, rz)
        w1 = _cross(ox, oy, oz, rx, ry, rz)
        w2 = _cross(ox, oy, oz, w1[0], w1[1], w1[2])
        co = _cross(ox, oy, oz, 0.0, vy, vz)
        o = ACC_WS0 + ACC_WS_STRIDE * k
        dydt[NQ + qo + WS_Y] = acc[o + 1] / mw + gy - (a0y + e1[1] + w2[1] + 2.0 * co[1])
        dydt[NQ + qo + WS_Z] = acc[o + 2] / mw + gz - (a0z + e1[2] + w2[2] + 2.0 * co[2])
        # rotation: axle frame omega_a = omega + (vphi, 0, vpsi); spin Om about e_a
        ax_, ay_, az_ = ox + vphi, oy, oz + vpsi
        eax, eay, eaz = -wpsi, 1.0, wphi
        gsx, gsy, gsz = _cross(ax_, ay_, az_, eax, eay, eaz)
        gyx = ay_ * az_ * (Iwx - Iwy)          # (omega_a x I omega_a)_x, Ix = Iz
        gyz = ax_ * ay_ * (Iwy - Iwx)
        cwx = oy * vpsi                       # (omega x theta_dot)_x
        cwz = -oy * vphi
        Omk = wk[WK_SPIN + k]
        dydt[NQ + qo + WS_ROLL] = (acc[o + 3] - gyx - Iwy * Omk * gsx) / Iwx - epx - cwx
        dydt[NQ + qo + WS_YAW] = (acc[o + 5] - gyz - Iwy * Omk * gsz) / Iwx - epz - cwz
        if spin_dof:
            # (D9b) spin: axisymmetric wheelset, I_spin dW/dt = T_a for its axial angular velocity
            # W = (omega + (vphi, 0, vpsi)) . e_a + Omega; the axle box carries no torque about the
            # axle, so T_a is the contact forces' torque; dOmega/dt = T_a / I_spin - d/dt[omega_a . e_a]
            # with d/dt omega_a = eps + (phi'', 0, psi'') + omega x (vphi, 0, vpsi)
            aphi, apsi = dydt[NQ + qo + WS_ROLL], dydt[NQ + qo + WS_YAW]
            dax = epx + aphi + oy * vpsi
            day = epy + oz * vphi - ox * vpsi
            daz = epz + apsi - oy * vphi
            dydt[NQ + SPIN0 + k] = wk[WK_TSPIN + k] / Iwy - (dax * eax + day * eay + daz * eaz)
        else:
            dydt[NQ + SPIN0 + k] = 0.0
    # track masses (D15)
    for k in range(2):
        to = TRK0 + TRK_STRIDE * k
        fw = fw0 if k == 0 else fw1
        yt, zt = y[to + TRK_Y], y[to + TRK_Z]
        vyt, vzt = y[NQ + to + TRK_Y], y[NQ + to + TRK_Z]
        a0y, a0z = fw[COL_A0Y], fw[COL_A0Z]
        ox, oy, oz = fw[COL_WX], fw[COL_WY], fw[COL_WZ]
        epx, epy, epz = fw[COL_EX], fw[COL_EY], fw[COL_EZ]
        gy, gz = fw[COL_GY], fw[COL_GZ]
        e1 = _cross(epx, epy, epz, 0.0, yt, zt)
        w1 = _cross(ox, oy, oz, 0.0, yt, zt)
        w2 = _cross(ox, oy, oz, w1[0], w1[1], w1[2])
        co = _cross(ox, oy, oz, 0.0, vyt, vzt)
        fy = acc[ACC_TRK0 + 2 * k] - p[P_KTY] * yt - p[P_CTY] * vyt
        fz = acc[ACC_TRK0 + 2 * k + 1] - p[P_KTZ] * zt - p[P_CTZ] * vzt
        dydt[NQ + to + TRK_Y] = fy / p[P_MTY] + gy - (a0y + e1[1] + w2[1] + 2.0 * co[1])
        dydt[NQ + to + TRK_Z] = fz / p[P_MTZ] + gz - (a0z + e1[2] + w2[2] + 2.0 * co[2])
    for i in range(NY):
        if not math.isfinite(dydt[i]):
            ok = 1
    return ok
