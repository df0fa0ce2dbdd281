"""Route simulation: a system over a route at constant speed -> histories, status, QF.

`simulate(route, system, v=...)` starts from the static equilibrium on
straight track (tcsim.system.static_equilibrium), integrates the equations
of relative motion (tcsim.vehicle) with the Rosenbrock method of solver.method
(tcsim.integrator: ROS2 by default), landing
every step on the events of the route (TC start and end as seen by each
frame; with `solver.kinks: impulse` the frames' angular-velocity jumps are
applied there), and returns a `SimResult`: status, the quality-function
integrals (QF1 of the paper, Eq. 5 of [1], and the felt readings QF1a, QF1d
of tcsim.quality) and, with
outputs="full", the time histories.

References
----------
[1] Woznica P., Zboinski K. (../shared/paper/), Eq. (5) (QF1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .integrator import (INFO_CLIMB, INFO_DERAIL, NQF, QF_DYN, QF_FELT, QF_IMPULSE, QF_NACC, QF_NJAC, QF_NLU, QF_NREJ,
                         QF_NRHS, QF_REL, QF_T, STATUS_CODES, method_table, rosenbrock)
from .state import (W_TORQUE, AUX_ADYN, AUX_AFELT, AUX_AFELT_BODY, AUX_W0, AUX_YDD, B_ROLL, B_Y, NW, TRK_Y, TRK_Z, W_ETA,
                    W_FX, W_FY, W_N, W_Q, W_SPIN, W_XI, W_Y, WS_Y, WS_YAW, TWO_AXLE, layout_of)
from .system import System, route_cached, static_equilibrium

__all__ = ["SimResult", "simulate", "start_of", "STATUS", "QF_NAMES"]

STATUS = STATUS_CODES
#: the quality-function values of every result (SimResult.qf keys) [m/s^2]
QF_NAMES = ("QF1", "QF1a", "QF1d", "QF1_impulse", "QF1_no_dirac")


@dataclass
class SimResult:
    """Result of `simulate`.

    status : "ok" | "diverged" | "derailed" | "non-finite"; reason : text.
    qf : {"QF1": relative-acceleration QF1 [m/s^2] (kink impulses included
        when solver.kinks is "impulse"), "QF1a": passenger-felt QF1 [m/s^2],
        "QF1d": QF1a with the quasi-static part removed [m/s^2],
        "QF1_impulse": the kink-impulse (Dirac) part included in QF1 [m/s^2],
        "QF1_no_dirac": QF1 - QF1_impulse [m/s^2]} (definitions:
        tcsim.quality); NaN when the run failed.
    v [m/s]; t [s], s [m] (body frame arc length) and `histories`
    (outputs="full"): y_b, ydd_b, a_felt (track plane), a_felt_body (body
    axes), a_dyn (a_felt minus its quasi-static part, QF1d), roll_b (n,);
    y_ws, yaw_ws (n, n_ws) the wheelsets in running order (two-axle: leading,
    trailing; bogie car: four); Q, Y, YQ, xi, eta, spin, Fx, Fy, N (n, 2 n_ws):
    the wheels of each wheelset, left then right (two-axle: lead-left, lead-right,
    trail-left, trail-right; names: `layout.wheel_names`); y_track, z_track (n, n_ws);
    state (n, ny) (tcsim.state: `layout` says which). Index with
    result["y_b"]. Histories keep one sample per nominal step. n_steps
    (stored samples), n_accepted accepted steps, n_rhs right-hand-side
    evaluations of the steps (the Jacobians' not counted), n_lu factorisations, n_jac Jacobians, n_rejected rejected steps,
    rejections_by_state: which state component's error estimate rejected
    them (NY,).
    """

    status: str
    reason: str
    qf: dict
    v: float
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    histories: dict = field(default_factory=dict)
    n_steps: int = 0
    n_jac: int = 0
    n_rejected: int = 0
    n_accepted: int = 0
    n_rhs: int = 0
    n_lu: int = 0
    rejections_by_state: np.ndarray = field(default_factory=lambda: np.zeros(0))
    layout: object = TWO_AXLE

    def __getitem__(self, name):
        return self.histories[name]

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def _nan_qf() -> dict:
    return {k: float("nan") for k in QF_NAMES}


def _reason(status, info, t, v, s0, lay=TWO_AXLE):
    s = s0 + v * t
    if status == 0:
        return "completed"
    if status == 3:
        return f"non-finite value at t = {t:.4f} s (s = {s:.2f} m)"
    code, val = int(info[0]), info[1]
    if status == 1:
        if code < 0:
            return f"singular iteration matrix at t = {t:.4f} s"
        return (f"{lay.dof_labels[code]} {val:+.4g} from its start, beyond the divergence limit at t = {t:.4f} s "
                f"(s = {s:.2f} m)")
    if code >= INFO_CLIMB:
        return (f"{lay.wheel_names[code - INFO_CLIMB]} wheel Y/Q = {val:.3f} beyond Nadal's limit for too long at "
                f"s = {s:.2f} m")
    k = code - INFO_DERAIL
    name = ("leading" if k == 0 else "trailing") if lay.n_ws == 2 else lay.dof_labels[lay.ws(k)].rsplit(" ", 1)[0]
    return (f"{name} wheelset {val * 1e3:.2f} mm off the rail centre "
            f"(flange limit) at s = {s:.2f} m").replace("wheelset wheelset", "wheelset")


def _events(route, solver, v, a, s_start, t_end, vehicle=None):
    """Breakpoints (TC start/end for every frame) and kink impulses: the
    events tuple of tcsim.integrator.rosenbrock. The frames: the layout's (body,
    wheelsets at +-a; with bogies, the frames at +-a_b and their wheelsets)."""
    evs = []
    kinks = {round(k.s, 9): k for k in route.kinks()}
    impulse = solver.kinks == "impulse"
    if vehicle is None or vehicle.bogie is None:
        frames = ((0, 0.0), (1, a), (2, -a))
    else:
        frames = tuple((body, off(vehicle.suspension.a, vehicle.bogie.a_b))
                       for _, body, off in layout_of(vehicle).frames)
    jumps = {}                                  # a kink's impulse jump is the same for every frame
    for s_k in getattr(route, "breakpoints", (route.tc_start, route.tc_end)):  # a whole curve has four
        for body, off in frames:
            t_k = (s_k - off - s_start) / v
            if 0.0 < t_k < t_end:
                kk = kinks.get(round(s_k, 9))
                if kk is None:
                    evs.append((t_k, -1, (0.0,) * 8))
                    continue
                # the frame's orientation jump applies in both readings; its
                # angular-velocity jump and its origin's velocity turn only with kinks: impulse (MODEL.md §2)
                if not impulse:
                    jump = (0.0,) * 6
                else:
                    jump = jumps.get(kk.s)
                    if jump is None:
                        jump = jumps[kk.s] = _impulse_jump(route, kk, v)
                evs.append((t_k, body, jump[:3] + (kk.dtheta, kk.phi) + jump[3:]))
    evs.sort(key=lambda e: e[0])
    ev_t = np.array([e[0] for e in evs], dtype=float)
    ev_b = np.array([e[1] for e in evs], dtype=np.int64)
    ev_dw = np.array([e[2] for e in evs], dtype=float).reshape(-1, 8)
    return ev_t, ev_b, ev_dw


def _q_transpose(dth, phi, r):
    """Q^T r, Q the rotation by dth [rad] about the frame's pitch axis (0, cos phi, -sin phi) (Rodrigues)."""
    ax = np.array([0.0, math.cos(phi), -math.sin(phi)])
    r = np.asarray(r, dtype=float)
    return r * math.cos(dth) - np.cross(ax, r) * math.sin(dth) + ax * (ax @ r) * (1.0 - math.cos(dth))


def _impulse_jump(route, kink, v):
    """(dw_x, dw_y, dw_z, dv_x, dv_y, dv_z) of a kink under kinks: impulse, in the frame's axes after it:
    dw = omega+ - Q^T omega- [rad/s] (the frame's angular-velocity jump, both sides in the same axes) and
    dv = v (Q^T e_x - e_x) [m/s] (the turn of the frame origin's velocity v e_x where the centre line
    z = h/2 kinks), so that u+ = Q^T u- - dw x r+ + dv keeps every body's absolute velocity."""
    eps = 1e-9 * max(1.0, route.l0)
    om = route.frame_kinematics(np.array([kink.s - eps, kink.s + eps]), v)["omega"]
    dw = om[1] - _q_transpose(kink.dtheta, kink.phi, om[0])
    dv = v * (_q_transpose(kink.dtheta, kink.phi, (1.0, 0.0, 0.0)) - np.array([1.0, 0.0, 0.0]))
    return tuple(float(x) for x in dw) + tuple(float(x) for x in dv)


def _histories(hist_t, hist_y, hist_aux, s_start, v, lay=TWO_AXLE):
    """(t, s, named histories) from the integrator's sample arrays."""
    t = hist_t.copy()
    Y = hist_y.copy()
    A = hist_aux.copy()
    nwh = 2 * lay.n_ws
    Wh = lambda j: A[:, [AUX_W0 + NW * w + j for w in range(nwh)]]  # noqa: E731
    Q = Wh(W_Q)
    Yf = Wh(W_Y)
    with np.errstate(divide="ignore", invalid="ignore"):
        YQ = np.where(Q > 1.0, Yf / Q, 0.0)
    ws_y = [lay.ws(k) + WS_Y for k in range(lay.n_ws)]
    ws_yaw = [lay.ws(k) + WS_YAW for k in range(lay.n_ws)]
    trk_y = [lay.trk(k) + TRK_Y for k in range(lay.n_ws)]
    trk_z = [lay.trk(k) + TRK_Z for k in range(lay.n_ws)]
    hist = {
        "y_b": Y[:, B_Y], "ydd_b": A[:, AUX_YDD], "a_felt": A[:, AUX_AFELT],
        "a_felt_body": A[:, AUX_AFELT_BODY], "a_dyn": A[:, AUX_ADYN], "roll_b": Y[:, B_ROLL],
        "y_ws": Y[:, ws_y], "yaw_ws": Y[:, ws_yaw], "Q": Q, "Y": Yf, "YQ": YQ,
        "xi": Wh(W_XI), "eta": Wh(W_ETA), "spin": Wh(W_SPIN), "Fx": Wh(W_FX), "Fy": Wh(W_FY),
        "N": Wh(W_N), "T_creep": Wh(W_TORQUE), "y_track": Y[:, trk_y], "z_track": Y[:, trk_z], "state": Y,
    }
    if lay.n_frames:
        fr = [lay.ws0 - lay.n_frames * 6 + 6 * f for f in range(lay.n_frames)]
        hist["y_frame"] = Y[:, [o + 1 for o in fr]]
        hist["yaw_frame"] = Y[:, [o + 5 for o in fr]]
    return t, s_start + v * t, hist


def _start_state(system, v, y0, free_wheelset, free_load):
    """(state, None) to start from, or (None, reason) when no equilibrium is found."""
    if y0 is not None:
        y = np.array(y0, dtype=float)
        ny = layout_of(system.vehicle).ny
        if y.shape != (ny,):
            raise ValueError(f"y0 must have shape ({ny},) (tcsim.state, {system.vehicle.topology}); got {y.shape}")
        return y, None
    try:
        return static_equilibrium(system, v, free_wheelset=free_wheelset, free_load=free_load), None
    except RuntimeError as e:
        return None, f"no static equilibrium: {e}"


_TABLES: dict = {}


def _table(method: str) -> tuple:
    """The integrator's table of solver.method (tcsim.integrator.method_table), built once per process."""
    tab = _TABLES.get(method)
    if tab is None:
        tab = _TABLES[method] = method_table(method)
    return tab


def start_of(route, system: System, y0=None) -> float:
    """Arc length [m] of the body frame where a simulation starts by default:
    from the static equilibrium (y0 None) the car sits unmoved on the straight
    until its leading wheelset reaches the TC, so it starts solver.lead_in
    before that (never before the route start); from a given y0, at 0."""
    if y0 is not None:
        return 0.0
    return max(0.0, route.tc_start - system.vehicle.reach - system.solver.lead_in)


def simulate(route, system: System, *, v: float, outputs: str = "full", y0: np.ndarray | None = None,
             s_start: float | None = None, s_end: float | None = None, qf_window: tuple | None = None,
             free_wheelset: bool = False, free_load: float = 0.0) -> SimResult:
    """Simulate the system over the route at constant speed v [m/s].

    Starts from the static equilibrium on straight track (cached) unless y0
    (NY-state, tcsim.state) is given; the body frame runs from s_start [m]
    (default `start_of`: solver.lead_in before the leading wheelset reaches
    the TC, since on the straight before it the car stays in its static
    equilibrium; 0 with a y0) to s_end [m] (default the route end). QF1 integrates |y_b''| over
    [TC start, TC end + 100 m] (or qf_window [m]) divided by its length
    (PAPER-NOTES §6, Eq. 5 of [1]). outputs: "full" (histories) or "qf" (no
    storage, the optimiser's path). free_wheelset, free_load: see
    tcsim.system.System.prepare. Never raises for a failed run: the status
    says what happened.
    """
    if outputs not in ("full", "qf"):
        raise ValueError(f"outputs must be 'full' or 'qf'; got {outputs!r}")
    if not isinstance(system, System):
        raise ValueError(f"system must be a tcsim.System; got {type(system).__name__}")
    s_end = route.length if s_end is None else float(s_end)
    s_start = start_of(route, system, y0) if s_start is None else float(s_start)
    if not s_end > s_start:
        raise ValueError(f"s_end ({s_end}) must exceed s_start ({s_start})")
    solver = system.solver
    prep = system.prepare(route, v, s_start=s_start, free_wheelset=free_wheelset, free_load=free_load,
                          s_max=s_end)
    y, why = _start_state(system, v, y0, free_wheelset, free_load)
    if y is None:
        return SimResult(status="diverged", reason=why, v=float(v), qf=_nan_qf())
    t_end = (s_end - s_start) / v
    lo, hi = qf_window if qf_window is not None else (route.tc_start, route.tc_end + 100.0)
    hi = min(hi, s_end)
    veh = system.vehicle
    ev_key = (solver.kinks, float(v), float(veh.suspension.a), float(s_start), float(t_end),
              None if veh.bogie is None else float(veh.bogie.a_b))
    events = route_cached("events", route, ev_key, lambda: _events(route, solver, v, veh.suspension.a, s_start, t_end,
                                                                     veh))
    store = outputs == "full"
    lay = layout_of(system.vehicle)
    NY, NQ = lay.ny, lay.nq
    nmax = 2 * int(math.ceil(t_end / solver.step)) + len(events[0]) + 8 if store else 1
    outs = (np.zeros(nmax), np.zeros((nmax, NY)), np.zeros((nmax, lay.naux)), np.zeros(NQF), np.zeros(2),
            np.zeros(NY))
    ew = np.ones(NY)
    ew[lay.spin0:NQ] = 0.0                  # the spin angles are cyclic: their errors change nothing
    if solver.error_fast_velocities == "exclude":
        ew[NQ + np.array(lay.fast_dofs)] = 0.0
    else:   # the stiff DOFs' velocities (wheelset z, roll, track) weighted: what rejected most steps
        ew[NQ + np.array(lay.fast_dofs)] = solver.error_fast_weight
    ctl = (solver.step, solver.jac_every, solver.jac_stale, solver.grow_max, solver.atol_q, solver.atol_u,
           solver.rtol, solver.step_min, ew)
    limits = (solver.nadal_limit, solver.derail_time, solver.y_derail, solver.y_diverge, solver.angle_diverge,
              y.copy())
    try:
        window = (lo, hi, 1.0 if solver.qf_rule == "parabola" else 0.0)
        status, nst = rosenbrock(y, t_end, prep.arrays, ctl, _table(solver.method), events, window, limits, store,
                                 outs)
    except (ValueError, ZeroDivisionError, FloatingPointError) as e:  # raised inside the numba kernels
        return SimResult(status="non-finite", reason=f"model evaluation failed: {e}", v=float(v), qf=_nan_qf())
    qf_out, info, diag = outs[3], outs[4], outs[5]
    L = hi - lo
    if status == 0 and L > 0:
        qf = {"QF1": (qf_out[QF_REL] + qf_out[QF_IMPULSE]) / L, "QF1a": qf_out[QF_FELT] / L,
              "QF1d": qf_out[QF_DYN] / L, "QF1_impulse": qf_out[QF_IMPULSE] / L,
              "QF1_no_dirac": qf_out[QF_REL] / L}
    else:
        qf = _nan_qf()
    res = SimResult(status=STATUS[status], reason=_reason(status, info, qf_out[QF_T], v, s_start, lay), qf=qf,
                    v=float(v), n_steps=int(nst), n_jac=int(qf_out[QF_NJAC]), n_rejected=int(qf_out[QF_NREJ]),
                    n_accepted=int(qf_out[QF_NACC]), n_rhs=int(qf_out[QF_NRHS]), n_lu=int(qf_out[QF_NLU]),
                    rejections_by_state=diag, layout=lay)
    if store:
        res.t, res.s, res.histories = _histories(outs[0][:nst], outs[1][:nst], outs[2][:nst], s_start, v, lay)
    return res
