"""Route simulation: integrator, static equilibrium, histories, status, QF.

Integrator: ROS2, the two-stage L-stable Rosenbrock-W method of Verwer,
Spee, Blom & Hundsdorfer [1] (order 2 for *any* Jacobian approximation, so
the Jacobian may be frozen over several steps):

    W = I - gamma h J,  gamma = 1 + 1/sqrt(2)
    W k1 = f(t, y)                                                    (R1)
    W k2 = f(t + h, y + h k1) - 2 k1                                  (R2)
    y_{n+1} = y + 3/2 h k1 + 1/2 h k2                                 (R3)

with a fixed step h (conf/solver), landed exactly on every breakpoint of the
route (TC start and end as seen by each body's frame, where the curvature
law or its slope may jump). J is the finite-difference Jacobian of the
accelerations, refreshed every `jac_every` steps; the second-order structure
dq/dt = u is used to reduce W to an 18 x 18 system (docs/dynamics.md, R4).
The stiff modes (Hertz contact, track masses, creep damping: eigenvalues of
some 1e3 1/s) are damped by the L-stable method instead of limiting h.

References
----------
[1] Verwer J.G., Spee E.J., Blom J.G., Hundsdorfer W., "A second-order
    Rosenbrock method applied to photochemical dispersion problems",
    SIAM J. Sci. Comput. 20 (1999) 1456-1480, Eqs. (2.1)-(2.3).
[2] Woznica P., Zboinski K. (../shared/paper/), Eq. (5) (QF1).
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from numba import njit

from .constants import GRAVITY
from .vehicle import (AUX_AFELT, AUX_AFELT_BODY, AUX_W0, AUX_YDD, NAUX, NQ, NW, NY, P_HCG, P_R0, P_S0, P_V,
                      VehicleParams, TrackParams, W_ETA, W_FX, W_FY, W_N, W_Q, W_SPIN, W_XI, W_Y,
                      accelerations, contact_lookup, geometry_table, pack_contact, pack_params, NCF, NS, WK_SIZE, WK_FLAG)

__all__ = ["SolverParams", "SimResult", "simulate", "static_equilibrium", "STATUS", "main", "load_defaults", "paper_route",
           "critical_speed", "straight_route", "curve_route", "offset_state"]

STATUS = ("ok", "diverged", "derailed", "non-finite")
#: stiff, quasi-static DOFs (wheelset z and roll, track masses) whose velocity
#: errors `error_fast_velocities: exclude` leaves out of the step control
_FAST_DOFS = (7, 8, 11, 12, 14, 15, 16, 17)
_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)


@dataclass(frozen=True)
class SolverParams:
    """Integrator and run-control settings (conf/solver/default.yaml).

    step [s] nominal (largest) ROS2 step; jac_every [-] accepted steps
    between Jacobian refreshes; jac_stale [-] age from which a rejected step
    refreshes the Jacobian (younger: the step is halved); atol_q [m or rad],
    atol_u [m/s or rad/s], rtol [-] tolerances of the embedded error estimate
    0.5 h |k1 + k2| (R5); step_min [s] smallest step;
    table_ds [m] grid of the frame/geometry tables; kinks "pointwise" |
    "impulse" (MODEL.md §2); qf_acc "relative" (QF1 of the paper, y_b''
    relative to the frame) | "felt" (passenger-felt, track plane) - which
    acceleration `qf["QF"]` uses; contact_smoothing [m] width over which
    the contact table's fields are averaged (tcsim.contact.pack_contact; 0 = the
    table as it is); tread_contact "single" | "multi": one tread
    candidate per wheel (the rigid table's touching point) or all the
    table's tread candidates, sharing the load elastically
    (tcsim.contact.pack_contact); fastsim_nx, fastsim_ny FASTSIM grid;
    nadal_limit [-] Y/Q beyond which a wheel counts as climbing;
    derail_time [s] how long it may last; y_derail [m] largest wheelset
    displacement relative to the rail (flange beyond); y_diverge [m] body or
    wheelset displacement taken as divergence; newton_tol [m/s^2] residual
    of the static equilibrium.
    """

    step: float = 2.0e-3
    jac_every: int = 50
    jac_stale: int = 1000
    atol_q: float = 5.0e-6
    atol_u: float = 5.0e-4
    rtol: float = 5.0e-4
    step_min: float = 1.0e-5
    grow_max: float = 2.0
    contact_smoothing: float = 0.0
    tread_contact: str = "single"
    error_fast_velocities: str = "include"  # | "exclude": faster, less accurate (see conf)
    table_ds: float = 0.01
    kinks: str = "pointwise"
    qf_acc: str = "relative"
    fastsim_nx: int = 8
    fastsim_ny: int = 8
    nadal_limit: float = 1.2
    derail_time: float = 0.05
    y_derail: float = 0.0115
    y_diverge: float = 0.1
    angle_diverge: float = 0.3
    newton_tol: float = 1.0e-8

    def __post_init__(self):
        if not self.step > 0:
            raise ValueError(f"solver.step must be > 0 s; got {self.step!r}")
        if self.jac_every < 1:
            raise ValueError(f"solver.jac_every must be >= 1; got {self.jac_every!r}")
        if self.kinks not in ("pointwise", "impulse"):
            raise ValueError(f"solver.kinks must be 'pointwise' or 'impulse'; got {self.kinks!r}")
        if self.qf_acc not in ("relative", "felt"):
            raise ValueError(f"solver.qf_acc must be 'relative' or 'felt'; got {self.qf_acc!r}")
        if self.tread_contact not in ("single", "multi"):
            raise ValueError(f"solver.tread_contact must be 'single' or 'multi'; got {self.tread_contact!r}")
        if self.contact_smoothing < 0:
            raise ValueError(f"solver.contact_smoothing must be >= 0 m; got {self.contact_smoothing!r}")
        if self.fastsim_nx < 1 or self.fastsim_ny < 1:
            raise ValueError("solver.fastsim_nx and fastsim_ny must be >= 1")


# ----------------------------------------------------------- linear algebra
@njit(cache=True)
def _lu(M, piv):
    """In-place LU with partial pivoting; returns 1 if singular."""
    n = M.shape[0]
    for k in range(n):
        m = k
        big = abs(M[k, k])
        for i in range(k + 1, n):
            if abs(M[i, k]) > big:
                big = abs(M[i, k])
                m = i
        piv[k] = m
        if big == 0.0 or not math.isfinite(big):
            return 1
        if m != k:
            for j in range(n):
                tmp = M[k, j]
                M[k, j] = M[m, j]
                M[m, j] = tmp
        inv = 1.0 / M[k, k]
        for i in range(k + 1, n):
            M[i, k] *= inv
            f = M[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    M[i, j] -= f * M[k, j]
    return 0


@njit(cache=True)
def _lu_solve(M, piv, b):
    n = M.shape[0]
    for k in range(n):
        m = piv[k]
        if m != k:
            tmp = b[k]
            b[k] = b[m]
            b[m] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= M[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= M[i, j] * b[j]
        b[i] = s / M[i, i]


@njit(cache=True)
def _jacobian(t, y, f0, p, fdata, fs0, fds, gdata, ctab, J, ytmp, ftmp, aux, wk):
    """Forward-difference Jacobian of the accelerations J (18, 36). The car
    body's columns (positions and velocities 0..5) reuse the contact forces
    of an evaluation at y (they do not depend on the body's state)."""
    accelerations(t, y, p, fdata, fs0, fds, gdata, ctab, ftmp, aux, wk)   # contact forces at y
    for jj in range(NY):
        j = jj if jj < 6 else (jj + 12 if jj < 12 else (jj - 6 if jj < 24 else jj))   # body 0..5, 18..23 first
        for i in range(NY):
            ytmp[i] = y[i]
        hj = 1e-7 if j < NQ else 1e-5
        ytmp[j] += hj
        wk[WK_FLAG] = 1.0 if jj < 12 else 0.0
        accelerations(t, ytmp, p, fdata, fs0, fds, gdata, ctab, ftmp, aux, wk)
        for i in range(NQ):
            J[i, j] = (ftmp[NQ + i] - f0[NQ + i]) / hj
    wk[WK_FLAG] = 0.0


@njit(cache=True)
def _build_W(J, h, M, piv):
    gh = _GAMMA * h
    for i in range(NQ):
        for j in range(NQ):
            M[i, j] = -gh * J[i, NQ + j] - gh * gh * J[i, j]
        M[i, i] += 1.0
    return _lu(M, piv)


@njit(cache=True)
def _solve_W(J, h, M, piv, f, k, tmp):
    """k = W^-1 f with W = I - gamma h [[0, I], [Kq, Cu]] (R4)."""
    gh = _GAMMA * h
    for i in range(NQ):
        s = f[NQ + i]
        for j in range(NQ):
            s += gh * J[i, j] * f[j]
        tmp[i] = s
    _lu_solve(M, piv, tmp)
    for i in range(NQ):
        k[NQ + i] = tmp[i]
        k[i] = f[i] + gh * tmp[i]


# ----------------------------------------------------------------- integrator
@njit(cache=True)
def _seg_integral(sa, sb, fa, fb, lo, hi):
    """Trapezoid integral of the linear interpolant over [sa, sb] cut to [lo, hi]."""
    if sb <= lo or sa >= hi or sb <= sa:
        return 0.0
    a = sa if sa > lo else lo
    b = sb if sb < hi else hi
    wa = (a - sa) / (sb - sa)
    wb = (b - sa) / (sb - sa)
    ga = fa + wa * (fb - fa)
    gb = fa + wb * (fb - fa)
    return 0.5 * (ga + gb) * (b - a)


@njit(cache=True)
def _check_state(y, aux, yq_lim, y_der, y_div, a_div, climb_t, h, t_lim, info):
    """0 ok, 1 diverged, 2 derailed. info[0] = which quantity, info[1] = value."""
    for i in range(NQ):
        lim = y_div
        if i in (3, 4, 5, 8, 9, 12, 13):
            lim = a_div
        if abs(y[i]) > lim:
            info[0] = i
            info[1] = y[i]
            return 1
    for k in range(2):
        yrel = y[6 + 4 * k] - y[14 + 2 * k]
        if abs(yrel) > y_der:
            info[0] = 100 + k
            info[1] = yrel
            return 2
    for w in range(4):
        ib = AUX_W0 + NW * w
        Q = aux[ib + W_Q]
        Yv = aux[ib + W_Y]
        if Q > 1.0 and Yv / Q > yq_lim:
            climb_t[w] += h
            if climb_t[w] > t_lim:
                info[0] = 200 + w
                info[1] = Yv / Q
                return 2
        else:
            climb_t[w] = 0.0
    return 0


@njit(cache=True)
def _integrate(y, t_end, h0, jac_every, jac_stale, grow_max, ew, atol_q, atol_u, rtol, h_min,
               p, fdata, fs0, fds, gdata, ctab,
               ev_t, ev_body, ev_dw, qf_lo, qf_hi,
               yq_lim, t_lim, y_der, y_div, a_div,
               store, hist_t, hist_y, hist_aux, qf_out, info, diag):
    """ROS2 (R1-R3) from t = 0 to t_end. Returns (status, n_stored).

    qf_out: [int |y_b''| ds, int |a_felt| ds, impulse part, t reached].
    """
    v = p[P_V]
    s0 = p[P_S0]
    n = NY
    f0 = np.zeros(n)
    f1 = np.zeros(n)
    k1 = np.zeros(n)
    k2 = np.zeros(n)
    yt = np.zeros(n)
    ftmp = np.zeros(n)
    tmp = np.zeros(NQ)
    aux = np.zeros(NAUX)
    aux1 = np.zeros(NAUX)
    wk = np.zeros(WK_SIZE)
    J = np.zeros((NQ, n))
    M = np.zeros((NQ, NQ))
    piv = np.zeros(NQ, dtype=np.int64)
    climb = np.zeros(4)
    t = 0.0
    istep = 0
    nst = 0
    iev = 0
    nev = ev_t.shape[0]
    h_fact = -1.0
    prev_s = 0.0
    prev_a = 0.0
    prev_f = 0.0
    have_prev = False
    q1 = 0.0
    q1a = 0.0
    qimp = 0.0
    status = 0
    age = -1
    njac = 0
    nrej = 0
    h_cur = h0
    t_store = 0.0
    while t < t_end - 1e-12:
        h = h_cur
        if t + h > t_end:
            h = t_end - t
        hit = -1
        if iev < nev and ev_t[iev] < t + h - 1e-12:
            h = ev_t[iev] - t
            hit = iev
        elif iev < nev and abs(ev_t[iev] - (t + h)) <= 1e-12:
            hit = iev
        bad = accelerations(t, y, p, fdata, fs0, fds, gdata, ctab, f0, aux, wk)
        if bad != 0:
            status = 3
            break
        s = s0 + v * t
        if store and nst < hist_t.shape[0] and t >= t_store - 1e-12:
            t_store = t + 0.999 * h0
            hist_t[nst] = t
            for i in range(n):
                hist_y[nst, i] = y[i]
            for i in range(NAUX):
                hist_aux[nst, i] = aux[i]
            nst += 1
        ac = abs(aux[0])
        af = abs(aux[1])
        if have_prev:
            q1 += _seg_integral(prev_s, s, prev_a, ac, qf_lo, qf_hi)
            q1a += _seg_integral(prev_s, s, prev_f, af, qf_lo, qf_hi)
        prev_s = s
        prev_a = ac
        prev_f = af
        have_prev = True
        st = _check_state(y, aux, yq_lim, y_der, y_div, a_div, climb, h, t_lim, info)
        if st != 0:
            status = st
            break
        # --- one ROS2 step, retried with a fresh Jacobian / half step (R5)
        while True:
            if age >= jac_every or age < 0:
                _jacobian(t, y, f0, p, fdata, fs0, fds, gdata, ctab, J, yt, ftmp, aux1, wk)
                age = 0
                h_fact = -1.0
                njac += 1
            if h != h_fact:
                if _build_W(J, h, M, piv) != 0:
                    status = 1
                    info[0] = -1
                    break
                h_fact = h
            _solve_W(J, h, M, piv, f0, k1, tmp)
            for i in range(n):
                yt[i] = y[i] + h * k1[i]
            bad = accelerations(t + h, yt, p, fdata, fs0, fds, gdata, ctab, f1, aux1, wk)
            if bad != 0:
                status = 3
                break
            for i in range(n):
                f1[i] -= 2.0 * k1[i]
            _solve_W(J, h, M, piv, f1, k2, tmp)
            err = 0.0
            iw = 0
            for i in range(n):
                sc = (atol_q if i < NQ else atol_u) + rtol * abs(y[i])
                e = 0.5 * h * abs(k1[i] + k2[i]) / sc * ew[i]
                if e > err:
                    err = e
                    iw = i
            if err > 1.0:
                diag[iw] += 1.0
            if err <= 1.0 or not math.isfinite(err) and h <= h_min:
                break
            if age >= jac_stale:
                age = -1          # refresh the Jacobian and retry
                nrej += 1
                continue
            if h <= h_min:
                break
            # standard controller for an order-1 estimate: h ~ err^(-1/2)
            fac = 0.9 / math.sqrt(err) if math.isfinite(err) else 0.1
            h = max(min(0.5, max(0.1, fac)) * h, h_min)
            hit = -1
            nrej += 1
        if status != 0:
            break
        for i in range(n):
            y[i] += 1.5 * h * k1[i] + 0.5 * h * k2[i]
            if not math.isfinite(y[i]):
                status = 3
        if status != 0:
            break
        age += 1
        grow = 0.9 / math.sqrt(err) if err > 0.0 else 2.0
        h_cur = min(h0, h * min(grow_max, max(1.0, grow)))
        t += h
        istep += 1
        if True:
            # apply every event reached (kink impulses)
            while iev < nev and ev_t[iev] <= t + 1e-12:
                b = ev_body[iev]
                if b >= 0:
                    dwx, dwy, dwz = ev_dw[iev, 0], ev_dw[iev, 1], ev_dw[iev, 2]
                    if b == 0:
                        rx, ry, rz = y[0], y[1], p[P_HCG] + y[2]
                        dvx = -(dwy * rz - dwz * ry)
                        dvy = -(dwz * rx - dwx * rz)
                        dvz = -(dwx * ry - dwy * rx)
                        y[NQ + 0] += dvx
                        y[NQ + 1] += dvy
                        y[NQ + 2] += dvz
                        y[NQ + 3] -= dwx
                        y[NQ + 4] -= dwy
                        y[NQ + 5] -= dwz
                        sk = s0 + v * t
                        if sk >= qf_lo and sk <= qf_hi:
                            qimp += v * abs(dvy)
                    else:
                        k = b - 1
                        qo = 6 + 4 * k
                        ry, rz = y[qo], p[P_R0] + y[qo + 1]
                        y[NQ + qo] += -(dwz * 0.0 - dwx * rz)
                        y[NQ + qo + 1] += -(dwx * ry - dwy * 0.0)
                        y[NQ + qo + 2] -= dwx
                        y[NQ + qo + 3] -= dwz
                        to = 14 + 2 * k
                        ry, rz = y[to], y[to + 1]
                        y[NQ + to] += dwx * rz
                        y[NQ + to + 1] += -dwx * ry
                    age = -1
                iev += 1
    qf_out[0] = q1
    qf_out[1] = q1a
    qf_out[2] = qimp
    qf_out[3] = t
    qf_out[4] = njac
    qf_out[5] = nrej
    return status, min(nst, hist_t.shape[0])


# ------------------------------------------------------------ preparation
_PACKED: dict[int, tuple[Any, np.ndarray, float]] = {}


def _packed_contact(contact, smooth=0.0, tread="multi"):
    """(packed array, centred rolling radius r0) of a contact table, cached per
    object, smoothing width [m] and tread model (tcsim.contact.pack_contact)."""
    key = (id(contact), float(smooth), tread)
    hit = _PACKED.get(key)
    if hit is not None and hit[0] is contact:
        return hit[1], hit[2]
    packed = pack_contact(contact, smooth, tread)
    out = np.zeros(NCF)
    contact_lookup(packed, 0.0, out)
    rr = []
    for w in range(2):   # the touching (smallest-gap) slot of each wheel at y = 0
        g = [out[2 + 8 * (NS * w + c)] for c in range(NS)]
        rr.append(out[2 + 8 * (NS * w + int(np.argmin(g))) + 1])
    r0 = 0.5 * (rr[0] + rr[1])
    if not (0.2 < r0 < 0.7):
        raise ValueError(f"contact table: centred rolling radius {r0!r} m is implausible (expected 0.2-0.7 m)")
    _PACKED[key] = (contact, packed, r0)
    return packed, r0


def _material(contact):
    """(mu, G, nu) of the wheel-rail pair: from the contact table's params
    (tcsim.contact.ContactParams, conf/contact) or the table's own attributes."""
    src = getattr(contact, "params", contact)
    try:
        return float(src.mu), float(src.G), float(src.nu)
    except AttributeError as e:
        raise ValueError(f"contact table must carry mu, G, nu (in .params or itself): {e}") from None


@dataclass(frozen=True)
class _Prepared:
    p: np.ndarray
    fdata: np.ndarray
    fs0: float
    fds: float
    gdata: np.ndarray
    ctab: np.ndarray
    r0: float


def _prepare(route, vehicle, track, contact, solver, v, *, s_start=0.0, free_wheelset=False,
             free_load=0.0, creep=True, s_max=None):
    if not (isinstance(v, (int, float)) and v > 0):
        raise ValueError(f"speed v must be a number > 0 m/s; got {v!r}")
    ctab, r0 = _packed_contact(contact, solver.contact_smoothing, solver.tread_contact)
    a = vehicle.suspension.a
    s_hi = (route.length if s_max is None else s_max) + a + 5.0
    ft = route.frame_table(v, ds=solver.table_ds, s_min=min(-20.0, s_start - a - 5.0), s_max=s_hi)
    n = ft.data.shape[0]
    gdata = geometry_table(route, ft.s0, ft.ds, n, a)
    mu, G, nu = _material(contact)
    p = pack_params(vehicle, track, v=float(v), r0=r0, mu=mu, G=G, nu=nu, nx=solver.fastsim_nx, ny=solver.fastsim_ny,
                    free_wheelset=free_wheelset, free_load=free_load, creep=creep, s_start=s_start)
    return _Prepared(p, ft.data, ft.s0, ft.ds, gdata, ctab, r0)


def _rhs(prep, t, y):
    f = np.zeros(NY)
    aux = np.zeros(NAUX)
    wk = np.zeros(WK_SIZE)
    bad = accelerations(t, y, prep.p, prep.fdata, prep.fs0, prep.fds, prep.gdata, prep.ctab, f, aux, wk)
    return f, aux, bad


def _straight_prepare(vehicle, track, contact, solver, v, *, creep=True, free_wheelset=False, free_load=0.0,
                      route=None):
    """The straight-track set-up of the static equilibrium (and of its
    linearisation, tcsim.modal): body frame at s = 10 m of a 40 m straight."""
    return _prepare(straight_route(40.0) if route is None else route, vehicle, track, contact, solver, v,
                    s_start=10.0, creep=creep, free_wheelset=free_wheelset, free_load=free_load, s_max=30.0)


_EQ_CACHE: dict = {}


def static_equilibrium(vehicle: VehicleParams, track: TrackParams, contact, solver: SolverParams, *,
                       v: float = 20.0, creep: bool = True, free_wheelset=False, free_load=0.0,
                       route=None):
    """Equilibrium positions on straight track (velocities zero), Newton's
    method on the accelerations with the finite-difference Jacobian.

    v [m/s] speed (spin v / r0, creepage denominators); creep False: the
    static problem without tangential forces. Cached per inputs.
    Returns the 36-state (positions, zero velocities) [m, rad].
    """
    key = (id(contact), vehicle, track, float(v), creep, free_wheelset, float(free_load),
           solver.fastsim_nx, solver.fastsim_ny, solver.newton_tol, solver.contact_smoothing, solver.tread_contact)
    hit = _EQ_CACHE.get(key)
    if hit is not None and hit[0] is contact:
        return hit[1].copy()
    prep = _straight_prepare(vehicle, track, contact, solver, v, creep=creep, free_wheelset=free_wheelset,
                             free_load=free_load, route=route)
    b, w = vehicle.body, vehicle.wheelset
    s_ = vehicle.suspension
    g = GRAVITY
    Q = (free_load / 2.0 if free_wheelset else b.mass * g / 4.0) + w.mass * g / 2.0
    y = np.zeros(NY)
    for k in range(2):
        zt = -(2 * Q + track.m_z * g) / track.k_z
        y[15 + 2 * k - 1 + 1] = zt
        y[7 + 4 * k] = zt - 5e-5
    if not free_wheelset:
        y[2] = -b.mass * g / (4 * s_.k_z) + y[7]
    J = np.zeros((NQ, NY))
    yt = np.zeros(NY)
    ft = np.zeros(NY)
    aux = np.zeros(NAUX)
    wk = np.zeros(WK_SIZE)
    active = np.arange(NQ) if not free_wheelset else np.arange(6, NQ)
    for it in range(60):
        f, _, bad = _rhs(prep, 0.0, y)
        if bad:
            raise RuntimeError("static equilibrium: non-finite accelerations")
        r = f[NQ:][active]
        if np.max(np.abs(r)) < solver.newton_tol:
            break
        _jacobian(0.0, y, f, prep.p, prep.fdata, prep.fs0, prep.fds, prep.gdata, prep.ctab, J, yt, ft, aux, wk)
        K = J[:, :NQ][np.ix_(active, active)]
        dq = np.linalg.lstsq(K, -r, rcond=None)[0]
        # limit the step so that a contact does not open (Hertz stiffness -> 0)
        big = np.max(np.abs(dq))
        y[active] += (min(1.0, 1e-3 / big) if big > 0 else 1.0) * dq
    else:
        raise RuntimeError(f"static equilibrium: Newton did not converge (residual {np.max(np.abs(r)):.3g} m/s^2)")
    _EQ_CACHE[key] = (contact, y.copy())
    return y


# ------------------------------------------------------------------ routes
def straight_route(length: float):
    """A straight track of `length` [m] (a Route with zero curvature)."""
    from .curves import Parabola3
    from .track import Route
    return Route(Parabola3(), l0=1.0, R=1e15, H=0.0, l_st=length, l_cc=0.0, name="straight")


def curve_route(R: float, H: float, *, l_st=50.0, l0=100.0, l_cc=400.0, hand="right", shape=None):
    """Straight + transition (default: 6th-degree y1) + long circular curve."""
    from .curves import standard_curve
    from .track import Route
    shape = shape if shape is not None else standard_curve(6, "y1")
    return Route(shape, l0=l0, R=R, H=H, hand=hand, l_st=l_st, l_cc=l_cc, name=f"curve R={R:g}")


# ------------------------------------------------------------------ results
_HIST_NAMES = ("y_b", "ydd_b", "a_felt", "a_felt_body", "roll_b", "y_ws", "yaw_ws", "Q", "Y", "YQ",
               "xi", "eta", "spin", "Fx", "Fy", "N", "y_track", "z_track")


@dataclass
class SimResult:
    """Result of `simulate`.

    status : "ok" | "diverged" | "derailed" | "non-finite"; reason : text.
    qf : {"QF1": relative-acceleration QF1 [m/s^2], "QF1a": passenger-felt
        QF1 [m/s^2], "QF": the one solver.qf_acc selects, "QF1_impulse": the
        kink-impulse part included in QF1}.
    t [s], s [m] (body frame arc length) and `histories` (outputs="full"):
    y_b, ydd_b, a_felt (track plane), a_felt_body (body axes), roll_b (n,);
    y_ws, yaw_ws (n, 2) leading/trailing; Q, Y, YQ, xi, eta, spin, Fx, Fy, N
    (n, 4): wheels lead-left, lead-right, trail-left, trail-right; y_track,
    z_track (n, 2); state (n, 36). Index with result["y_b"]. Histories keep
    one sample per nominal step. n_steps (stored samples), n_jac Jacobians,
    n_rejected rejected steps, rejections_by_state: which state component's
    error estimate rejected them (36,).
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
    rejections_by_state: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __getitem__(self, name):
        return self.histories[name]

    @property
    def ok(self) -> bool:
        return self.status == "ok"


_QNAMES = ["body x", "body y", "body z", "body roll", "body pitch", "body yaw"] + \
    [f"{w} wheelset {q}" for w in ("leading", "trailing") for q in ("y", "z", "roll", "yaw")] + \
    [f"{w} track {q}" for w in ("leading", "trailing") for q in ("y", "z")]


def _reason(status, info, t, v, s0):
    s = s0 + v * t
    if status == 0:
        return "completed"
    if status == 3:
        return f"non-finite value at t = {t:.4f} s (s = {s:.2f} m)"
    code, val = int(info[0]), info[1]
    if status == 1:
        if code < 0:
            return f"singular iteration matrix at t = {t:.4f} s"
        return f"{_QNAMES[code]} = {val:.4g} beyond the divergence limit at t = {t:.4f} s (s = {s:.2f} m)"
    if code >= 200:
        names = ["leading left", "leading right", "trailing left", "trailing right"]
        return f"{names[code - 200]} wheel Y/Q = {val:.3f} beyond Nadal's limit for too long at s = {s:.2f} m"
    return (f"{'leading' if code == 100 else 'trailing'} wheelset {val * 1e3:.2f} mm off the rail centre "
            f"(flange limit) at s = {s:.2f} m")


def _events(route, solver, v, a, s_start, t_end):
    """Breakpoints (TC start/end for every frame) and kink impulses."""
    evs = []
    kinks = {round(k.s, 9): k for k in route.kinks()} if solver.kinks == "impulse" else {}
    for s_k in (route.tc_start, route.tc_end):
        for body, off in ((0, 0.0), (1, a), (2, -a)):
            t_k = (s_k - off - s_start) / v
            if 0.0 < t_k < t_end:
                kk = kinks.get(round(s_k, 9))
                dw = (0.0, 0.0, 0.0) if kk is None else tuple(v * c for c in kk.domega_per_v)
                evs.append((t_k, body if kk is not None else -1, dw))
    evs.sort(key=lambda e: e[0])
    ev_t = np.array([e[0] for e in evs], dtype=float)
    ev_b = np.array([e[1] for e in evs], dtype=np.int64)
    ev_dw = np.array([e[2] for e in evs], dtype=float).reshape(-1, 3)
    return ev_t, ev_b, ev_dw


def simulate(route, vehicle: VehicleParams, track: TrackParams, contact, solver: SolverParams, *,
             v: float, outputs: str = "full", y0: np.ndarray | None = None, s_start: float = 0.0,
             s_end: float | None = None, qf_window: tuple | None = None, free_wheelset: bool = False,
             free_load: float = 0.0) -> SimResult:
    """Simulate the vehicle over the route at constant speed v [m/s].

    Starts from the static equilibrium on straight track (cached) unless y0
    (36-state) is given; the body frame runs from s_start to s_end (default
    the route end). QF1 integrates |y_b''| over [TC start, TC end + 100 m]
    (or qf_window) divided by its length (PAPER-NOTES §6, Eq. 5 of [2]).
    outputs: "full" (histories) or "qf" (no storage, the optimiser's path).
    Never raises for a failed run: the status says what happened.
    """
    if outputs not in ("full", "qf"):
        raise ValueError(f"outputs must be 'full' or 'qf'; got {outputs!r}")
    s_end = route.length if s_end is None else float(s_end)
    if not s_end > s_start:
        raise ValueError(f"s_end ({s_end}) must exceed s_start ({s_start})")
    prep = _prepare(route, vehicle, track, contact, solver, v, s_start=s_start, free_wheelset=free_wheelset,
                    free_load=free_load, s_max=s_end)
    if y0 is None:
        try:
            y = static_equilibrium(vehicle, track, contact, solver, v=v, free_wheelset=free_wheelset,
                                   free_load=free_load)
        except RuntimeError as e:
            nan = float("nan")
            return SimResult(status="diverged", reason=f"no static equilibrium: {e}", v=float(v),
                             qf={"QF1": nan, "QF1a": nan, "QF1_impulse": nan, "QF": nan})
    else:
        y = np.array(y0, dtype=float)
        if y.shape != (NY,):
            raise ValueError(f"y0 must have shape ({NY},); got {y.shape}")
    t_end = (s_end - s_start) / v
    lo, hi = qf_window if qf_window is not None else (route.tc_start, route.tc_end + 100.0)
    hi = min(hi, s_end)
    ev_t, ev_b, ev_dw = _events(route, solver, v, vehicle.suspension.a, s_start, t_end)
    store = outputs == "full"
    nmax = 2 * int(math.ceil(t_end / solver.step)) + len(ev_t) + 8 if store else 1
    hist_t = np.zeros(nmax)
    hist_y = np.zeros((nmax, NY))
    hist_aux = np.zeros((nmax, NAUX))
    qf_out = np.zeros(6)
    info = np.zeros(2)
    diag = np.zeros(NY)
    ew = np.ones(NY)
    if solver.error_fast_velocities == "exclude":
        ew[NQ + np.array(_FAST_DOFS)] = 0.0
    try:
        status, nst = _integrate(
            y, t_end, solver.step, solver.jac_every, solver.jac_stale, solver.grow_max, ew,
            solver.atol_q, solver.atol_u, solver.rtol, solver.step_min,
            prep.p, prep.fdata, prep.fs0, prep.fds, prep.gdata, prep.ctab,
            ev_t, ev_b, ev_dw, lo, hi, solver.nadal_limit, solver.derail_time, solver.y_derail,
            solver.y_diverge, solver.angle_diverge, store, hist_t, hist_y, hist_aux, qf_out, info, diag)
    except (ValueError, ZeroDivisionError, FloatingPointError) as e:  # raised inside the numba kernels
        nan = float("nan")
        return SimResult(status="non-finite", reason=f"model evaluation failed: {e}", v=float(v),
                         qf={"QF1": nan, "QF1a": nan, "QF1_impulse": nan, "QF": nan})
    L = hi - lo
    st = STATUS[status]
    if status == 0 and L > 0:
        q1 = (qf_out[0] + qf_out[2]) / L
        q1a = qf_out[1] / L
        qf = {"QF1": q1, "QF1a": q1a, "QF1_impulse": qf_out[2] / L}
        qf["QF"] = q1 if solver.qf_acc == "relative" else q1a
    else:
        nan = float("nan")
        qf = {"QF1": nan, "QF1a": nan, "QF1_impulse": nan, "QF": nan}
    res = SimResult(status=st, reason=_reason(status, info, qf_out[3], v, s_start), qf=qf, v=float(v),
                    n_steps=int(nst), n_jac=int(qf_out[4]), n_rejected=int(qf_out[5]),
                    rejections_by_state=diag)
    if store:
        t = hist_t[:nst].copy()
        Y = hist_y[:nst].copy()
        A = hist_aux[:nst].copy()
        res.t = t
        res.s = s_start + v * t
        Wh = lambda j: A[:, [AUX_W0 + NW * w + j for w in range(4)]]  # noqa: E731
        Q = Wh(W_Q)
        Yf = Wh(W_Y)
        with np.errstate(divide="ignore", invalid="ignore"):
            YQ = np.where(Q > 1.0, Yf / Q, 0.0)
        res.histories = {
            "y_b": Y[:, 1], "ydd_b": A[:, AUX_YDD], "a_felt": A[:, AUX_AFELT],
            "a_felt_body": A[:, AUX_AFELT_BODY], "roll_b": Y[:, 3],
            "y_ws": Y[:, [6, 10]], "yaw_ws": Y[:, [9, 13]], "Q": Q, "Y": Yf, "YQ": YQ,
            "xi": Wh(W_XI), "eta": Wh(W_ETA), "spin": Wh(W_SPIN), "Fx": Wh(W_FX), "Fy": Wh(W_FY),
            "N": Wh(W_N), "y_track": Y[:, [14, 16]], "z_track": Y[:, [15, 17]], "state": Y,
        }
    return res


# --------------------------------------------------------- critical speed
def offset_state(y, contact, y_off, smooth=0.0, tread="multi"):
    """Copy of the state y with both wheelsets moved laterally by y_off [m]
    onto the contact table's rigid position there (roll and height follow the
    table, so the start carries no spurious penetration)."""
    packed, _ = _packed_contact(contact, smooth, tread)
    o0, o1 = np.zeros(NCF), np.zeros(NCF)
    contact_lookup(packed, 0.0, o0)
    contact_lookup(packed, y_off, o1)
    y = np.array(y, dtype=float)
    for k in range(2):
        y[6 + 4 * k] += y_off
        y[7 + 4 * k] += o1[1] - o0[1]
        y[8 + 4 * k] += o1[0] - o0[0]
    return y


def _hunting_amplitude(vehicle, track, contact, solver, v, y_off=0.005, t_sim=8.0):
    route = straight_route(v * t_sim + 60.0)
    y0 = offset_state(static_equilibrium(vehicle, track, contact, solver, v=v), contact, y_off,
                      solver.contact_smoothing, solver.tread_contact)
    res = simulate(route, vehicle, track, contact, solver, v=v, y0=y0, s_start=10.0,
                   s_end=10.0 + v * t_sim, qf_window=(10.0, 10.0 + v * t_sim))
    if res.status != "ok":
        return np.inf, res
    n = len(res.t)
    tail = res["y_ws"][int(0.75 * n):, 0]
    return float(np.max(tail) - np.min(tail)) / 2.0, res


def _decay_from(vehicle, track, contact, solver, v, y_off=1e-3, length=300.0):
    """Straight track, both wheelsets y_off [m] off centre (raw offset, as
    MODEL.md §6 check 3): (max |y| of either wheelset over the last 80 m,
    status). A decaying motion ends well below y_off."""
    y0 = static_equilibrium(vehicle, track, contact, solver, v=v)
    y0[6] += y_off
    y0[10] += y_off
    res = simulate(straight_route(length + 100.0), vehicle, track, contact, solver, v=v, y0=y0, s_start=10.0,
                   s_end=10.0 + length, qf_window=(10.0, 10.0 + length))
    if res.status != "ok":
        return np.inf, res.status
    tail = res.s > 10.0 + length - 80.0
    return float(np.max(np.abs(res["y_ws"][tail]))), res.status


def _bisect(f, lo, hi, tol):
    """Boundary between f(lo) = False and f(hi) = True (bisection to tol)."""
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if f(mid):
            hi = mid
        else:
            lo = mid
    return lo, hi


def critical_speed(vehicle, track, contact, solver, v_routes=(24.26, 30.79), v_max=100.0, y_off=0.005,
                   t_sim=10.0, threshold=5e-4, tol=0.5, band_grid=(10.0, 12.5, 15.0, 17.5, 20.0, 22.5, 25.0,
                                                                   27.5, 30.0), y_small=1e-3):
    """Non-linear stability on straight track (MODEL.md §6 check 3).

    (a) decay: both wheelsets y_small [m] off centre at each route speed;
        the largest |y| over the last 80 m of 300 m (decays if < y_small / 3).
    (b) wheelset hunting: the lowest speed above max(v_routes) at which a
        y_off [m] start keeps a limit cycle (half peak-to-peak amplitude of the
        leading wheelset over the last quarter of t_sim [s] > threshold [m], or
        a failed run), by bisection to tol [m/s] between max(v_routes) and
        v_max (inf if v_max is stable; the routes' speed itself if unstable).
    (c) lower-speed instability bands (body modes): the same criterion on
        band_grid [m/s], band edges refined by bisection to tol.
    Returns a dict: decay {v: (max |y| [m], decays)}, v_crit [m/s],
    v_crit_bracket (stable, unstable) [m/s], bands [(v_from, v_to)] [m/s]
    (edges: the first / last unstable speed found, to tol; a band starting
    at band_grid[0] may extend below it, one ending at max(v_routes) reaches
    the route speeds), grid {v: amplitude [m]}.
    """
    amp_cache = {}

    def amp(v):
        v = round(float(v), 6)
        if v not in amp_cache:
            amp_cache[v] = _hunting_amplitude(vehicle, track, contact, solver, v, y_off, t_sim)[0]
        return amp_cache[v]

    unstable = lambda v: amp(v) > threshold  # noqa: E731
    decay = {}
    for v in v_routes:
        m, st = _decay_from(vehicle, track, contact, solver, float(v), y_small)
        decay[float(v)] = (m, bool(st == "ok" and m < y_small / 3.0))
    v_top = float(max(v_routes))
    if unstable(v_top):
        v_crit, bracket = v_top, (float("nan"), v_top)
    elif not unstable(v_max):
        v_crit, bracket = float("inf"), (float(v_max), float("inf"))
    else:
        bracket = _bisect(unstable, v_top, float(v_max), tol)
        v_crit = bracket[1]
    grid = [float(v) for v in band_grid if v < v_top]
    flags = [unstable(v) for v in grid]
    bands = []
    for i, (v, bad) in enumerate(zip(grid, flags)):
        if not bad:
            continue
        if bands and bands[-1][2] == i - 1:
            bands[-1][1], bands[-1][2] = v, i
            continue
        lo = _bisect(unstable, grid[i - 1], v, tol)[1] if i > 0 else v
        bands.append([lo, v, i])
    out_bands = []
    for lo, hi, i in bands:
        if i + 1 < len(grid):
            hi = _bisect(lambda x: not unstable(x), hi, grid[i + 1], tol)[0]
        elif unstable(v_top):
            hi = v_top           # the band reaches the route speeds
        elif hi < v_top:
            hi = _bisect(lambda x: not unstable(x), hi, v_top, tol)[0]
        out_bands.append((float(lo), float(hi)))
    return {"decay": decay, "v_crit": float(v_crit), "v_crit_bracket": tuple(float(x) for x in bracket),
            "bands": out_bands, "grid": dict(sorted(amp_cache.items())), "y_off": y_off, "threshold": threshold}


# ------------------------------------------------------------------ command line
def load_defaults(overrides: Sequence[str] = ()):
    """(vehicle, track, contact table, solver) from the composed conf tree."""
    from pipeline.config import build, compose
    cfg = compose(list(overrides))
    vehicle = build(cfg.vehicle, VehicleParams)
    track = build(cfg.track, TrackParams)
    solver = build(cfg.solver, SolverParams)
    from . import contact as _contact
    table = _contact.contact_table(build(cfg.contact, _contact.ContactParams))
    return vehicle, track, table, solver, cfg


def paper_route(number: int, shape=None, hand: str | None = None):
    """(Route, v) of route 1-6 of the paper from conf/route/route<number>.yaml
    (PAPER-NOTES §5); shape default the route's initial standard curve, hand
    default the file's."""
    import dataclasses

    from pipeline.config import build, compose

    from .curves import standard_curve
    from .track import RouteSpec
    if number not in range(1, 7):
        raise ValueError(f"route must be 1-6; got {number!r}")
    spec = build(compose([f"route=route{number}"]).route, RouteSpec)
    if hand is not None:
        spec = dataclasses.replace(spec, hand=hand)
    shape = standard_curve(spec.degree, spec.initial) if shape is None else shape
    return spec.route(shape), spec.v


def _plot(path, results, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for label, r in results:
        a1.plot(r.s, r["y_b"] * 1e3, label=label)
        a2.plot(r.s, r["ydd_b"], label=f"{label}: QF1 = {r.qf['QF1']:.4f} m/s^2", lw=0.8)
    a1.set_ylabel("body lateral displacement y_b [mm]")
    a2.set_ylabel("body lateral acceleration y_b'' [m/s^2]")
    a2.set_xlabel("distance s [m]")
    a1.set_title(title)
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m tcsim.simulate",
        description="Simulate the 2-axle freight car (18 DOF, flexible track, S1002/UIC60, FASTSIM) over a "
                    "route of the paper, or find the non-linear critical speed.",
        epilog="Examples:\n  python -m tcsim.simulate --route 1 --plot out.png\n"
               "  python -m tcsim.simulate --degree 8 --variant y2 --v 24.26 --l0 134.75\n"
               "  python -m tcsim.simulate critical-speed --set vehicle=hsfv1_literal",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", nargs="?", default="route", choices=["route", "critical-speed"],
                    help="'route' (default): simulate a route; 'critical-speed': straight-track stability (decay from "
                         "1 mm at the route speeds, hunting speed by bisection, lower-speed bands)")
    ap.add_argument("--route", type=int, choices=range(1, 7),
                    help="paper route 1-6 as configured in conf/route/route<N>.yaml (PAPER-NOTES §5)")
    ap.add_argument("--degree", type=int, help="degree of the standard curve (with --variant)")
    ap.add_argument("--variant", default="y1", help="standard curve variant y1 | y2 | y (odd degree)")
    ap.add_argument("--v", type=float, help="speed [m/s] (default: the route's)")
    ap.add_argument("--l0", type=float, help="transition length [m] (default: the route's)")
    ap.add_argument("--R", type=float, default=600.0, help="circular-curve radius [m] (600; with --degree)")
    ap.add_argument("--H", type=float, default=0.15, help="superelevation [m] (0.15; with --degree)")
    ap.add_argument("--hand", default="right", choices=["left", "right"], help="curve direction (with --degree)")
    ap.add_argument("--kinks", choices=["pointwise", "impulse"], help="override solver.kinks")
    ap.add_argument("--no-parabola", action="store_true", help="do not compare with the 3rd-degree parabola")
    ap.add_argument("--offset", type=float, default=5.0, help="critical-speed: initial offset [mm] (5)")
    ap.add_argument("--plot", help="write body y_b and y_b'' against distance to this PNG")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VAL",
                    help="Hydra override of the conf tree, e.g. --set solver.step=0.001")
    args = ap.parse_args(argv)
    overrides = list(args.set) + ([f"solver.kinks={args.kinks}"] if args.kinks else [])
    vehicle, track, table, solver, _ = load_defaults(overrides)
    if args.command == "critical-speed":
        import time as _time
        t0 = _time.perf_counter()
        res = critical_speed(vehicle, track, table, solver, y_off=args.offset * 1e-3)
        print(f"vehicle {vehicle.name} (c_y = {vehicle.suspension.c_y:g} N s/m per corner), "
              f"tread contact {solver.tread_contact}, contact smoothing {solver.contact_smoothing:g} m, "
              f"spin {vehicle.wheelset.spin}; straight track")
        print("(a) decay from 1 mm (both wheelsets), max |y| over the last 80 m of 300 m (MODEL.md §6 check 3):")
        for v, (m, ok) in res["decay"].items():
            print(f"      v = {v:6.2f} m/s: {m * 1e3:7.3f} mm  {'decays' if ok else 'DOES NOT DECAY'}")
        lo, hi = res["v_crit_bracket"]
        vc = res["v_crit"]
        print(f"(b) wheelset-hunting critical speed (lowest speed above the route speeds with a sustained limit "
              f"cycle from {args.offset:g} mm, half p-p > {res['threshold'] * 1e3:g} mm over the last 2.5 s of 10 s):")
        if math.isinf(vc):
            print(f"      none up to {lo:.1f} m/s")
        elif math.isnan(lo):
            print(f"      UNSTABLE already at the route speed {vc:.2f} m/s")
        else:
            print(f"      v_crit = {vc:.1f} m/s ({vc * 3.6:.0f} km/h; stable at {lo:.1f}, unstable at {hi:.1f} m/s)")
        g0 = min(res["grid"]) if res["grid"] else 0.0
        print(f"(c) lower-speed instability bands from {args.offset:g} mm (body modes; grid 10-30 m/s): "
              + (", ".join(f"{'<= ' if a <= g0 else ''}{a:.1f} - {b:.1f} m/s" for a, b in res["bands"])
                 if res["bands"] else "none"))
        print("    amplitudes evaluated [mm]: " + ", ".join(f"{v:g}: {a * 1e3:.2f}" for v, a in res["grid"].items()))
        print(f"    ({_time.perf_counter() - t0:.0f} s)")
        return 0
    from .curves import Parabola3, standard_curve
    from .track import Route
    hand, R, H = args.hand, args.R, args.H
    if args.route is not None:
        # the route as configured (conf/route/route<N>.yaml, tcsim.track.RouteSpec)
        from pipeline.config import build, compose
        from .track import RouteSpec
        spec = build(compose([f"route=route{args.route}"]).route, RouteSpec)
        deg, v, l0, var = spec.degree, spec.v, spec.l0, spec.initial
        hand, R, H = spec.hand, spec.R, spec.H
    elif args.degree is not None:
        if args.v is None or args.l0 is None:
            ap.error("--degree needs --v and --l0 (or use --route)")
        deg, v, l0, var = args.degree, args.v, args.l0, args.variant
    else:
        ap.error("give --route N or --degree/--variant/--v/--l0")
    v = args.v or v
    l0 = args.l0 or l0
    shapes = [(f"{var} (n={deg})", standard_curve(deg, var))]
    if not args.no_parabola:
        shapes.append(("3rd-degree parabola", Parabola3()))
    results = []
    for label, sh in shapes:
        route = Route(sh, l0=l0, R=R, H=H, hand=hand)
        r = simulate(route, vehicle, track, table, solver, v=v, outputs="full")
        results.append((label, r))
        print(f"{label:22s} v={v:.2f} m/s l0={l0:.2f} m: status {r.status} ({r.reason}); "
              f"QF1 = {r.qf['QF1']:.5f} m/s^2, QF1a = {r.qf['QF1a']:.5f} m/s^2")
    if args.plot:
        _plot(args.plot, results, f"v = {v:.2f} m/s, l0 = {l0:.2f} m, R = {R:g} m, H = {H:g} m, "
                                  f"kinks {solver.kinks}")
        print(f"wrote {args.plot}")
    return 0 if all(r.status == "ok" for _, r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
