"""Rosenbrock methods on a prepared system: ROS2 (the default), ROS34PW2, RODAS3, ROS3P.

Every method is written in one form (the derivative form of a Rosenbrock
method, Hairer & Wanner [2], IV.7, with U_i = gamma h k_i):

    W = I - gamma h J
    W k_i = f(t + c_i h, y + h sum_{j<i} a_ij k_j) + sum_{j<i} C_ij k_j     (R1, R2)
    y_{n+1} = y + h sum_i m_i k_i                                           (R3)
    err = e_fac h |sum_i e_i k_i|   (the embedded method's difference)       (R5)

so one stage costs one right-hand side and one pair of triangular solves
with the same factorised W. The methods (`METHODS`, solver.method):

- ros2: ROS2 of Verwer, Spee, Blom & Hundsdorfer [1], gamma = 1 + 1/sqrt(2),
  2 stages, order 2 for *any* Jacobian approximation (a W-method: the
  Jacobian may be frozen over several steps), L-stable; error estimate
  0.5 h |k1 + k2| (order 1);
- ros34pw2: ROS34PW2 of Rang & Angermann [3], 4 stages, order 3 as a
  W-method (any Jacobian), stiffly accurate, L-stable, embedded order 2;
- rodas3: RODAS3 of Sandu et al. [4] (Hairer & Wanner's RODAS family),
  4 stages, order 3 with the exact Jacobian, stiffly accurate, L-stable,
  embedded order 2;
- ros3p: ROS3P of Lang & Verwer [5], 3 stages, order 3 with the exact
  Jacobian, A-stable (R(inf) = -0.73, not L-stable), embedded order 2.

The time derivative f_t of the non-autonomous terms is not formed: for the
W-methods that is one more admissible Jacobian approximation (that of the
autonomous form without its time column); RODAS3 and ROS3P, like any
Rosenbrock method that is not a W-method, lose an order with it and with a
Jacobian frozen over several steps (docs/performance.md measures them).
The coefficients are those of the papers' tables in their own notation
(alpha_ij, gamma_ij, b_i, b^_i), turned into the form above by `_k_form`;
tests/test_integrator.py checks every table against the order conditions.

The step is the nominal step h (tcsim/params/solver), landed exactly on every event
time (TC start and end as seen by each body's frame, where the curvature law
or its slope may jump). J is the finite-difference Jacobian of the
accelerations, refreshed every `jac_every` steps; the second-order structure
dq/dt = u is used to reduce W to an NQ x NQ system (docs/dynamics.md, R4).
The stiff modes (Hertz contact, track masses, creep damping: eigenvalues of
some 1e3 1/s) are damped by the L-stable methods instead of limiting h.

The integrator works on any prepared system (tcsim.system.Prepared.arrays,
the "model" tuple (p, fdata, fs0, fds, gdata, ctab) of
tcsim.vehicle.accelerations) with a small set of argument tuples:

    ctl     (h0, jac_every, jac_stale, grow_max, atol_q, atol_u, rtol, h_min, ew)
    tab     a method's table (`method_table`)
    events  (t (n,), body (n,) int: -1 breakpoint, 0 body, 1/2 wheelset frame,
             kink (n, 8): the frame's angular-velocity jump there [rad/s] (3;
             zero but with kinks: impulse), its pitch jump [rad], the cant
             angle there [rad] and the turn of the frame origin's velocity
             [m/s] (3; zero but with kinks: impulse))
    window  (s_lo, s_hi, rule): arc-length window of the quality-function integrals [m] and their rule
            (0 trapezoid over the steps, each event's value the one after it; 1 parabola through three
            consecutive step points, each event's integrand taken on both sides of it: solver.qf_rule)
    limits  (yq_lim, t_lim, y_derail, y_diverge, angle_diverge, y_ref): y_ref (NY,) the
            state the excursions y_diverge, angle_diverge are measured from
    outs    (hist_t, hist_y, hist_aux, qf_out, info, diag)

References
----------
[1] Verwer J.G., Spee E.J., Blom J.G., Hundsdorfer W., "A second-order
    Rosenbrock method applied to photochemical dispersion problems",
    SIAM J. Sci. Comput. 20 (1999) 1456-1480, Eqs. (2.1)-(2.3).
[2] Hairer E., Wanner G., Solving Ordinary Differential Equations II,
    2nd ed., Springer 1996, Sect. IV.7 (Eqs. 7.4', 7.25; order conditions
    Table 7.1).
[3] Rang J., Angermann L., "New Rosenbrock W-methods of order 3 for partial
    differential algebraic equations of index 1", BIT 45 (2005) 761-787,
    the coefficients of ROS34PW2.
[4] Sandu A., Verwer J.G., Blom J.G., Spee E.J., Carmichael G.R., Potra F.A.,
    "Benchmarking stiff ODE solvers for atmospheric chemistry problems II:
    Rosenbrock solvers", Atmos. Environ. 31 (1997) 3459-3472 (RODAS3).
[5] Lang J., Verwer J.G., "ROS3P - an accurate third-order Rosenbrock solver
    designed for parabolic problems", BIT 41 (2001) 731-738.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .bogie import rhs
from .state import (SPIN0, ANGLES, AUX_ADYN, AUX_AFELT, AUX_W0, AUX_YDD, B_X, B_Y, B_Z, B_ROLL, B_PITCH, B_YAW,
                    BG_ANGLES, BG_FR0, BG_NAUX, BG_NQ, BG_NWS, BG_SPIN0, BG_TRK0, BG_WS0, FR_STRIDE, NAUX, NQ,
                    NW, NY, TRK0, TRK_STRIDE, TRK_Y, TRK_Z, W_Q, W_Y, WS0, WS_ROLL, WS_STRIDE, WS_Y, WS_YAW, WS_Z)
from .vehicle import BWK_FLAG, P_HCG, P_HF, P_R0, P_S0, P_TOPO, P_V, WK_FLAG, work_size

__all__ = ["rosenbrock", "method_table", "METHODS", "fd_jacobian", "lu", "lu_solve", "build_W", "solve_W", "QF_REL", "QF_FELT",
           "QF_IMPULSE", "QF_T", "QF_NJAC", "QF_NREJ", "QF_DYN", "QF_NRHS", "QF_NACC", "QF_NLU", "NQF", "STATUS_CODES",
           "INFO_DERAIL", "INFO_CLIMB"]

GAMMA = 1.0 + 1.0 / math.sqrt(2.0)      # ROS2's gamma [1]


# ------------------------------------------------------------ method tables
def _k_form(gamma, alpha, gam, b, b_hat):
    """(a, C, m, e) of the derivative form (module docstring) from a method in the papers' notation:
    stage i evaluates f at y + h sum_j alpha_ij k'_j and W k'_i = f(...) + (gamma_ij part), with
    Gamma = gam + gamma I (gam strictly lower), weights b, embedded b_hat ([2], Eq. 7.4'). With
    U = h Gamma k' ([2], 7.25: a = alpha Gamma^-1, C = diag(1/gamma) - Gamma^-1, m = b Gamma^-1) and
    U_i = gamma h k_i: a = gamma alpha Gamma^-1, C = gamma (diag(1/gamma) - Gamma^-1), m = gamma b Gamma^-1."""
    alpha, gam = np.asarray(alpha, float), np.asarray(gam, float)
    s = alpha.shape[0]
    Gi = np.linalg.inv(gam + gamma * np.eye(s))
    a = gamma * alpha @ Gi
    C = gamma * (np.eye(s) / gamma - Gi)
    m = gamma * np.asarray(b, float) @ Gi
    mh = gamma * np.asarray(b_hat, float) @ Gi
    a[np.abs(a) < 1e-14] = 0.0
    C[np.abs(C) < 1e-14] = 0.0
    np.fill_diagonal(C, 0.0)
    return a, C, m, m - mh


def _ros34pw2():
    """ROS34PW2, Rang & Angermann [3] (their table of ROS34PW2, in the notation alpha_ij, gamma_ij)."""
    g = 4.3586652150845900e-01
    al = np.zeros((4, 4))
    gm = np.zeros((4, 4))
    al[1, 0] = 8.7173304301691801e-01
    al[2, 0], al[2, 1] = 8.4457060015369423e-01, -1.1299064236484185e-01
    al[3, 2] = 1.0
    gm[1, 0] = -8.7173304301691801e-01
    gm[2, 0], gm[2, 1] = -9.0338057013044082e-01, 5.4180672388095326e-02
    gm[3, 0], gm[3, 1], gm[3, 2] = 2.4212380706095346e-01, -1.2232505839045147e+00, 5.4526025533510214e-01
    b = (2.4212380706095346e-01, -1.2232505839045147e+00, 1.5452602553351020e+00, 4.3586652150845900e-01)
    bh = (3.7810903145819369e-01, -9.6042292212423178e-02, 0.5, 2.1793326075422950e-01)
    return g, al, gm, b, bh


def _hw(gamma, a_hw, c_hw, m_hw, mh_hw):
    """A method given in the transformed form of Hairer & Wanner [2] (7.25: a_ij, c_ij, m_i, m^_i) back in the
    papers' notation (alpha, gamma_ij, b, b^), for `_k_form`."""
    s = len(m_hw)
    G = np.linalg.inv(np.eye(s) / gamma - np.asarray(c_hw, float))
    return (gamma, np.asarray(a_hw, float) @ G, G - gamma * np.eye(s), np.asarray(m_hw, float) @ G,
            np.asarray(mh_hw, float) @ G)


def _rodas3():
    """RODAS3 (Sandu et al. [4]), given there in the transformed form: gamma = 1/2, a31 = a41 = 2, a43 = 1,
    c21 = 4, c31 = 1, c32 = -1, c41 = 1, c42 = -1, c43 = -8/3, m = (2, 0, 1, 1), error weights (0, 0, 0, 1)."""
    a = np.zeros((4, 4))
    c = np.zeros((4, 4))
    a[2, 0] = a[3, 0] = 2.0
    a[3, 2] = 1.0
    c[1, 0], c[2, 0], c[2, 1], c[3, 0], c[3, 1], c[3, 2] = 4.0, 1.0, -1.0, 1.0, -1.0, -8.0 / 3.0
    m = np.array([2.0, 0.0, 1.0, 1.0])
    return _hw(0.5, a, c, m, m - np.array([0.0, 0.0, 0.0, 1.0]))


def _ros3p():
    """ROS3P, Lang & Verwer [5] (their Table, transformed form): gamma = 1/2 + sqrt(3)/6,
    a21 = a31 = 1/gamma, c21 = -1.607695154586736, c31 = -3.464101615137755, c32 = -1.732050807568877,
    m = (2, 0.5773502691896258, 0.4226497308103742), m^ = (2.113248654051871, 1, 0.4226497308103742)."""
    g = 0.5 + math.sqrt(3.0) / 6.0
    a = np.zeros((3, 3))
    c = np.zeros((3, 3))
    a[1, 0] = a[2, 0] = 1.0 / g
    c[1, 0], c[2, 0], c[2, 1] = -1.607695154586736, -3.464101615137755, -1.732050807568877
    return _hw(g, a, c, (2.0, 0.5773502691896258, 0.4226497308103742),
               (2.113248654051871, 1.0, 0.4226497308103742))


def method_table(name: str) -> tuple:
    """The integrator's table of method `name` (`METHODS`): (stages, gamma, estimate order q, e_fac,
    a (s, s), C (s, s), m (s,), e (s,), c (s,)) of the derivative form (module docstring); c_i = sum_j
    alpha_ij, the stage times. ROS2 is written with its own exact coefficients (a21 = 1, C21 = -2,
    m = (3/2, 1/2), e = (1, 1) with e_fac = 1/2), so that it computes what it always did, bit for bit."""
    if name == "ros2":
        a = np.array([[0.0, 0.0], [1.0, 0.0]])
        C = np.array([[0.0, 0.0], [-2.0, 0.0]])
        return (np.int64(2), GAMMA, 1.0, 0.5, a, C, np.array([1.5, 0.5]), np.array([1.0, 1.0]),
                np.array([0.0, 1.0]))
    if name not in METHODS:
        raise ValueError(f"solver.method must be one of {tuple(METHODS)}; got {name!r}")
    g, al, gm, b, bh = METHODS[name]()
    a, C, m, e = _k_form(g, al, gm, b, bh)
    c = np.asarray(al, float).sum(axis=1)
    return (np.int64(a.shape[0]), float(g), 2.0, 1.0, np.ascontiguousarray(a), np.ascontiguousarray(C),
            np.ascontiguousarray(m), np.ascontiguousarray(e), np.ascontiguousarray(c))


#: solver.method -> the papers' coefficients (gamma, alpha, gamma_ij, b, b^); ros2 is built by `method_table`
METHODS = {"ros2": None, "ros34pw2": _ros34pw2, "rodas3": _rodas3, "ros3p": _ros3p}

# qf_out slots written by `rosenbrock`
QF_REL = 0        # integral of |y_b''| over the window [m^2/s^2 ... times m: (m/s^2) m]
QF_FELT = 1       # integral of |felt lateral acceleration| over the window [(m/s^2) m]
QF_IMPULSE = 2    # the kink impulses' part of the QF_REL integral [(m/s^2) m]
QF_T = 3          # time reached [s]
QF_NJAC = 4       # Jacobian evaluations [-]
QF_NREJ = 5       # rejected steps [-]
QF_DYN = 6        # integral of |felt minus quasi-static lateral acceleration| (QF1d) over the window [(m/s^2) m]
QF_NRHS = 7       # right-hand-side evaluations of the steps (the Jacobians' own not counted) [-]
QF_NACC = 8       # accepted steps [-]
QF_NLU = 9        # factorisations of W [-]
NQF = 10
#: status codes returned by `rosenbrock`
STATUS_CODES = ("ok", "diverged", "derailed", "non-finite")
INFO_DERAIL = 100  # info[0] = INFO_DERAIL + k: wheelset k beyond the flange limit
INFO_CLIMB = 200   # info[0] = INFO_CLIMB + wheel: Y/Q beyond Nadal's limit too long


# ----------------------------------------------------------- linear algebra
# _nrt=False (here, in the right-hand side and in its look-up and FASTSIM kernels): these kernels
# allocate nothing, so they skip numba's reference counting of every array they receive
# (10 % of a simulation before; docs/performance.md). `rosenbrock` allocates its work arrays and keeps it.
@njit(cache=True, error_model="numpy", _nrt=False)
def lu(M, piv):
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


@njit(cache=True, error_model="numpy", _nrt=False)
def lu_solve(M, piv, b):
    """Solve in place with the factors of `lu`."""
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


# the wheelset-side columns of the Jacobian, paired: column c of the leading wheelset (its positions y, z, roll,
# yaw, its track mass's y, z, the same velocities and its spin rate) and column c of the trailing one
_PAIR0 = np.array([WS0 + i for i in range(WS_STRIDE)] + [TRK0 + i for i in range(TRK_STRIDE)]
                  + [NQ + WS0 + i for i in range(WS_STRIDE)] + [NQ + TRK0 + i for i in range(TRK_STRIDE)]
                  + [NQ + SPIN0], dtype=np.int64)
_PAIR1 = np.array([WS0 + WS_STRIDE + i for i in range(WS_STRIDE)] + [TRK0 + TRK_STRIDE + i for i in range(TRK_STRIDE)]
                  + [NQ + WS0 + WS_STRIDE + i for i in range(WS_STRIDE)]
                  + [NQ + TRK0 + TRK_STRIDE + i for i in range(TRK_STRIDE)] + [NQ + SPIN0 + 1], dtype=np.int64)
# owner of each acceleration row: -1 the car body, 0 / 1 the leading / trailing wheelset side (wheelset, track
# mass, spin)
_ROW_SIDE = np.array([-1] * WS0 + [0] * WS_STRIDE + [1] * WS_STRIDE + [0] * TRK_STRIDE + [1] * TRK_STRIDE + [0, 1],
                     dtype=np.int64)


@njit(cache=True, error_model="numpy", _nrt=False)
def fd_jacobian(t, y, f0, model, J, ytmp, ftmp, aux, wk, fresh=False):
    """Forward-difference Jacobian of the accelerations J (NQ, NY) at (t, y)
    of either topology (`_fd_jacobian_two_axle`, `_fd_jacobian_bogie`)."""
    if model[0][P_TOPO] > 0.5:
        _fd_jacobian_bogie(t, y, f0, model, J, ytmp, ftmp, aux, wk, fresh)
    else:
        _fd_jacobian_two_axle(t, y, f0, model, J, ytmp, ftmp, aux, wk, fresh)


@njit(cache=True, error_model="numpy", _nrt=False)
def _fd_jacobian_two_axle(t, y, f0, model, J, ytmp, ftmp, aux, wk, fresh=False):
    """Forward-difference Jacobian of the accelerations J (NQ, NY) at (t, y),
    f0 = dy/dt there. fresh: the work array wk already holds the contact
    forces of an evaluation at (t, y) (the step's own, with no evaluation at
    another state since), so none is repeated here. The car body's columns (positions and velocities)
    reuse the contact forces of an evaluation at y (they do not depend on
    the body's state): they are taken first, with the work array's reuse flag.
    The two wheelset sides are coupled only through the car body, so each
    column of the leading side is differenced together with the same column
    of the trailing side (each side's rows are its own column's); the body's
    rows of the pair are separated by one more evaluation with the contact
    forces reused, the leading column alone (the suspension does not depend
    on the contact forces)."""
    p, fdata, fs0, fds, gdata, ctab = model
    if not fresh:
        rhs(t, y, p, fdata, fs0, fds, gdata, ctab, ftmp, aux, wk)   # contact forces at y
    nb = WS0                                    # the car body's DOFs come first (tcsim.state)
    for i in range(NY):
        ytmp[i] = y[i]
    for jj in range(2 * nb):                    # body positions, then body velocities
        j = jj if jj < nb else NQ + jj - nb
        ytmp[j] = y[j] + (1e-7 if j < NQ else 1e-5)
        hj = ytmp[j] - y[j]
        wk[WK_FLAG] = 1.0
        rhs(t, ytmp, p, fdata, fs0, fds, gdata, ctab, ftmp, aux, wk)
        ytmp[j] = y[j]
        for i in range(NQ):
            J[i, j] = (ftmp[NQ + i] - f0[NQ + i]) / hj
    for j in range(SPIN0, NQ):
        for i in range(NQ):
            J[i, j] = 0.0                       # the spin angles are cyclic: nothing depends on them
    for c in range(_PAIR0.shape[0]):
        j0, j1 = _PAIR0[c], _PAIR1[c]
        step = 1e-7 if j0 < NQ else 1e-5
        ytmp[j0] = y[j0] + step
        ytmp[j1] = y[j1] + step
        h0, h1 = ytmp[j0] - y[j0], ytmp[j1] - y[j1]
        wk[WK_FLAG] = 0.0
        rhs(t, ytmp, p, fdata, fs0, fds, gdata, ctab, ftmp, aux, wk)
        for i in range(NQ):
            d = ftmp[NQ + i] - f0[NQ + i]
            side = _ROW_SIDE[i]
            J[i, j0] = d / h0 if side == 0 else 0.0
            J[i, j1] = d / h1 if side == 1 else 0.0
            if side < 0:
                J[i, j1] = d                    # both columns' change, separated below
        ytmp[j1] = y[j1]
        wk[WK_FLAG] = 1.0                       # the leading column alone: the body's rows
        rhs(t, ytmp, p, fdata, fs0, fds, gdata, ctab, ftmp, aux, wk)
        ytmp[j0] = y[j0]
        for i in range(nb):
            d0 = ftmp[NQ + i] - f0[NQ + i]
            J[i, j0] = d0 / h0
            J[i, j1] = (J[i, j1] - d0) / h1
    wk[WK_FLAG] = 0.0


# the bogie topology's Jacobian: the car body's and the frames' columns reuse the contact forces (which depend on
# the wheelsets and track masses only); the four wheelset sides are coupled only through their frames, so column
# c of every wheelset side is differenced at once (each side's rows its own), and one more evaluation with the
# contact forces reused and only the leading wheelset of each bogie moved separates the frames' rows
@njit(cache=True, error_model="numpy", _nrt=False)
def _bg_col(c, k):
    """State index of column c (0..12: wheelset y, z, roll, yaw, track y, z, their velocities, spin rate) of
    wheelset side k in the bogie state."""
    if c < WS_STRIDE:
        return BG_WS0 + WS_STRIDE * k + c
    if c < WS_STRIDE + TRK_STRIDE:
        return BG_TRK0 + TRK_STRIDE * k + c - WS_STRIDE
    if c < 2 * WS_STRIDE + TRK_STRIDE:
        return BG_NQ + BG_WS0 + WS_STRIDE * k + c - WS_STRIDE - TRK_STRIDE
    if c < 2 * WS_STRIDE + 2 * TRK_STRIDE:
        return BG_NQ + BG_TRK0 + TRK_STRIDE * k + c - 2 * WS_STRIDE - TRK_STRIDE
    return BG_NQ + BG_SPIN0 + k


@njit(cache=True, error_model="numpy", _nrt=False)
def _bg_row_side(i):
    """Owner of acceleration row i of the bogie state: -2 the car body, 10 + f frame f, k wheelset side k
    (wheelset, track mass, spin)."""
    if i < BG_FR0:
        return -2
    if i < BG_WS0:
        return 10 + (i - BG_FR0) // FR_STRIDE
    if i < BG_TRK0:
        return (i - BG_WS0) // WS_STRIDE
    if i < BG_SPIN0:
        return (i - BG_TRK0) // TRK_STRIDE
    return i - BG_SPIN0


@njit(cache=True, error_model="numpy", _nrt=False)
def _fd_jacobian_bogie(t, y, f0, model, J, ytmp, ftmp, aux, wk, fresh=False):
    p, fdata, fs0, fds, gdata, ctab = model
    nq = BG_NQ
    if not fresh:
        rhs(t, y, p, fdata, fs0, fds, gdata, ctab, ftmp, aux, wk)   # contact forces at y
    nb = BG_WS0                                 # the car body's and the frames' DOFs come first (tcsim.state)
    for i in range(2 * nq):
        ytmp[i] = y[i]
    for jj in range(2 * nb):
        j = jj if jj < nb else nq + jj - nb
        ytmp[j] = y[j] + (1e-7 if j < nq else 1e-5)
        hj = ytmp[j] - y[j]
        wk[BWK_FLAG] = 1.0
        rhs(t, ytmp, p, fdata, fs0, fds, gdata, ctab, ftmp, aux, wk)
        ytmp[j] = y[j]
        for i in range(nq):
            J[i, j] = (ftmp[nq + i] - f0[nq + i]) / hj
    for j in range(BG_SPIN0, nq):
        for i in range(nq):
            J[i, j] = 0.0
    for c in range(2 * WS_STRIDE + 2 * TRK_STRIDE + 1):
        step = 1e-7 if c < WS_STRIDE + TRK_STRIDE else 1e-5
        for k in range(BG_NWS):
            j = _bg_col(c, k)
            ytmp[j] = y[j] + step
        wk[BWK_FLAG] = 0.0
        rhs(t, ytmp, p, fdata, fs0, fds, gdata, ctab, ftmp, aux, wk)
        for i in range(nq):
            d = ftmp[nq + i] - f0[nq + i]
            side = _bg_row_side(i)
            for k in range(BG_NWS):
                j = _bg_col(c, k)
                if side == k:
                    J[i, j] = d / (ytmp[j] - y[j])
                elif side >= 10 and (k // 2) == side - 10:
                    J[i, j] = d            # both wheelsets of the frame: separated below
                else:
                    J[i, j] = 0.0
        for k in (1, 3):                        # the trailing wheelset of each bogie back
            j = _bg_col(c, k)
            ytmp[j] = y[j]
        wk[BWK_FLAG] = 1.0
        rhs(t, ytmp, p, fdata, fs0, fds, gdata, ctab, ftmp, aux, wk)
        for f in range(2):
            j0 = _bg_col(c, 2 * f)
            j1 = _bg_col(c, 2 * f + 1)
            h0 = ytmp[j0] - y[j0]
            h1 = (y[j1] + step) - y[j1]
            for i in range(BG_FR0 + FR_STRIDE * f, BG_FR0 + FR_STRIDE * (f + 1)):
                d0 = ftmp[nq + i] - f0[nq + i]
                J[i, j0] = d0 / h0
                J[i, j1] = (J[i, j1] - d0) / h1
        for k in (0, 2):
            j = _bg_col(c, k)
            ytmp[j] = y[j]
    wk[BWK_FLAG] = 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def build_W(J, gh, M, piv, GJ):
    """Factorise the NQ x NQ reduction of W = I - gh J (gh = gamma h) (R4) and keep GJ = gh Kq (the position
    columns of J times gh, as `solve_W` multiplies them: the same products); returns 1 if singular."""
    nq = M.shape[0]
    for i in range(nq):
        for j in range(nq):
            M[i, j] = -gh * J[i, nq + j] - gh * gh * J[i, j]
            GJ[i, j] = gh * J[i, j]
        M[i, i] += 1.0
    return lu(M, piv)


@njit(cache=True, error_model="numpy", _nrt=False)
def solve_W(GJ, gh, M, piv, f, k, off, tmp):
    """k[off:off + ny] = W^-1 f with W = I - gh [[0, I], [Kq, Cu]] (R4), gh = gamma h, GJ = gh Kq (`build_W`)."""
    nq = M.shape[0]
    for i in range(nq):
        s = f[nq + i]
        for j in range(nq):
            s += GJ[i, j] * f[j]
        tmp[i] = s
    lu_solve(M, piv, tmp)
    for i in range(nq):
        k[off + nq + i] = tmp[i]
        k[off + i] = f[i] + gh * tmp[i]


@njit(cache=True, error_model="numpy", _nrt=False)
def _stage_state(y, h, a, K, st, n, yt):
    """yt = y + h sum_{j < st} a[st, j] k_j (R2's argument); K holds the stages one after the other."""
    for i in range(n):
        acc = 0.0
        for j in range(st):
            if a[st, j] != 0.0:
                acc += a[st, j] * K[j * n + i]
        yt[i] = y[i] + h * acc


@njit(cache=True, error_model="numpy", _nrt=False)
def _stage_rhs(f, C, K, st, n):
    """f += sum_{j < st} C[st, j] k_j (R2's right-hand side)."""
    for j in range(st):
        c = C[st, j]
        if c != 0.0:
            o = j * n
            for i in range(n):
                f[i] += c * K[o + i]


# ------------------------------------------------------------ step pieces
@njit(cache=True, error_model="numpy", _nrt=False)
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


@njit(cache=True, error_model="numpy", _nrt=False)
def _seg_parabola(s0, s1, s2, f0, f1, f2, lo, hi):
    """Integral over [s1, s2] cut to [lo, hi] of the parabola through (s0, f0), (s1, f1), (s2, f2), s0 < s1 < s2
    (qf_rule parabola: exact for a quadratic integrand, local error O(h^4) against the trapezoid's O(h^3))."""
    if s2 <= lo or s1 >= hi or s2 <= s1 or s1 <= s0:
        return 0.0
    h1 = s1 - s0
    h2 = s2 - s1
    d12 = (f2 - f1) / h2
    c2 = (d12 - (f1 - f0) / h1) / (h1 + h2)
    c1 = d12 - c2 * h2
    ua = (lo if lo > s1 else s1) - s1
    ub = (hi if hi < s2 else s2) - s1
    return f1 * (ub - ua) + 0.5 * c1 * (ub * ub - ua * ua) + c2 / 3.0 * (ub * ub * ub - ua * ua * ua)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _check_layout(y, aux, limits, climb_t, h, info, n_lim, angles, ws0, trk0, nws):
    """0 ok, 1 diverged, 2 derailed, for a state layout: its first n_lim positions limited (the spin angles
    after them are cyclic), `angles` those limited as angles, nws wheelsets at ws0 on track masses at trk0
    (2 nws wheels in aux). info[0] = which quantity, info[1] = value."""
    yq_lim, t_lim, y_der, y_div, a_div, y_ref = limits
    for i in range(n_lim):
        lim = y_div
        if i in angles:
            lim = a_div
        if abs(y[i] - y_ref[i]) > lim:          # the excursion from the start (the static equilibrium)
            info[0] = i
            info[1] = y[i] - y_ref[i]
            return 1
    for k in range(nws):
        yrel = y[ws0 + WS_STRIDE * k + WS_Y] - y[trk0 + TRK_STRIDE * k + TRK_Y]
        if abs(yrel) > y_der:
            info[0] = INFO_DERAIL + k
            info[1] = yrel
            return 2
    for w in range(2 * nws):
        ib = AUX_W0 + NW * w
        Q = aux[ib + W_Q]
        Yv = aux[ib + W_Y]
        if Q > 1.0 and Yv / Q > yq_lim:
            climb_t[w] += h
            if climb_t[w] > t_lim:
                info[0] = INFO_CLIMB + w
                info[1] = Yv / Q
                return 2
        else:
            climb_t[w] = 0.0
    return 0


@njit(cache=True, error_model="numpy", _nrt=False)
def _check_state(y, aux, limits, climb_t, h, info):
    """`_check_layout` of the two-axle topology (two wheelsets, four wheels)."""
    return _check_layout(y, aux, limits, climb_t, h, info, SPIN0, ANGLES, WS0, TRK0, 2)


@njit(cache=True, error_model="numpy", _nrt=False)
def _rot_back(dth, phi, x, y_, z):
    """Q^T (x, y, z): Q the rotation by dth [rad] about the frame axis
    a = (0, cos phi, -sin phi) (the pitch axis of R = Rz Ry(theta) Rx(phi) in
    the frame's own axes; Rodrigues' formula)."""
    ay, az = math.cos(phi), -math.sin(phi)
    c, s = math.cos(dth), math.sin(dth)
    cx, cy, cz = ay * z - az * y_, az * x, -ay * x          # a x r
    d = (ay * y_ + az * z) * (1.0 - c)                       # (a . r)(1 - cos)
    return x * c - cx * s, y_ * c - cy * s + ay * d, z * c - cz * s + az * d


@njit(cache=True, error_model="numpy", _nrt=False)
def _pitch_jump(y, b, dth, phi, p):
    """The relative state of frame b's bodies (0 body, 1 / 2 leading /
    trailing wheelset with its track mass) after its frame's pitch jumps by
    dth [rad] at a ramp kink (the centre line z = h/2 turns), the absolute
    pose and velocities kept: positions and velocities r <- Q^T r, angles
    theta <- theta - dth a (small angles). The wheelsets and track masses
    keep x = 0 on their frames (not a DOF)."""
    if dth == 0.0:
        return
    ay, az = math.cos(phi), -math.sin(phi)
    if b == 0:
        hcg = p[P_HCG]
        x, y_, z = _rot_back(dth, phi, y[B_X], y[B_Y], hcg + y[B_Z])
        y[B_X], y[B_Y], y[B_Z] = x, y_, z - hcg
        x, y_, z = _rot_back(dth, phi, y[NQ + B_X], y[NQ + B_Y], y[NQ + B_Z])
        y[NQ + B_X], y[NQ + B_Y], y[NQ + B_Z] = x, y_, z
        y[B_PITCH] -= dth * ay
        y[B_YAW] -= dth * az
        x, y_, z = _rot_back(dth, phi, y[NQ + B_ROLL], y[NQ + B_PITCH], y[NQ + B_YAW])
        y[NQ + B_ROLL], y[NQ + B_PITCH], y[NQ + B_YAW] = x, y_, z
        return
    k = b - 1
    qo = WS0 + WS_STRIDE * k
    r0 = p[P_R0]
    _, y_, z = _rot_back(dth, phi, 0.0, y[qo + WS_Y], r0 + y[qo + WS_Z])
    y[qo + WS_Y], y[qo + WS_Z] = y_, z - r0
    _, y_, z = _rot_back(dth, phi, 0.0, y[NQ + qo + WS_Y], y[NQ + qo + WS_Z])
    y[NQ + qo + WS_Y], y[NQ + qo + WS_Z] = y_, z
    y[qo + WS_YAW] -= dth * az
    x, _, z = _rot_back(dth, phi, y[NQ + qo + WS_ROLL], 0.0, y[NQ + qo + WS_YAW])
    y[NQ + qo + WS_ROLL], y[NQ + qo + WS_YAW] = x, z
    to = TRK0 + TRK_STRIDE * k
    _, y_, z = _rot_back(dth, phi, 0.0, y[to + TRK_Y], y[to + TRK_Z])
    y[to + TRK_Y], y[to + TRK_Z] = y_, z
    _, y_, z = _rot_back(dth, phi, 0.0, y[NQ + to + TRK_Y], y[NQ + to + TRK_Z])
    y[NQ + to + TRK_Y], y[NQ + to + TRK_Z] = y_, z


@njit(cache=True, error_model="numpy", _nrt=False)
def _kink_jump(y, b, dwx, dwy, dwz, p):
    """Relative velocities after the jump (dwx, dwy, dwz) [rad/s] of the
    angular velocity of frame b (0 body, 1 leading, 2 trailing wheelset with
    its track mass) at a kink, the absolute velocities kept (MODEL.md §2,
    kinks: impulse). Returns the body's lateral velocity jump [m/s] (0 for a
    wheelset frame)."""
    if b == 0:
        rx, ry, rz = y[B_X], y[B_Y], p[P_HCG] + y[B_Z]
        dvx = -(dwy * rz - dwz * ry)
        dvy = -(dwz * rx - dwx * rz)
        dvz = -(dwx * ry - dwy * rx)
        y[NQ + B_X] += dvx
        y[NQ + B_Y] += dvy
        y[NQ + B_Z] += dvz
        y[NQ + B_ROLL] -= dwx
        y[NQ + B_PITCH] -= dwy
        y[NQ + B_YAW] -= dwz
        return dvy
    k = b - 1
    qo = WS0 + WS_STRIDE * k
    ry, rz = y[qo + WS_Y], p[P_R0] + y[qo + WS_Z]
    y[NQ + qo + WS_Y] += -(dwz * 0.0 - dwx * rz)
    y[NQ + qo + WS_Z] += -(dwx * ry - dwy * 0.0)
    y[NQ + qo + WS_ROLL] -= dwx
    y[NQ + qo + WS_YAW] -= dwz
    to = TRK0 + TRK_STRIDE * k
    ry, rz = y[to + TRK_Y], y[to + TRK_Z]
    y[NQ + to + TRK_Y] += dwx * rz
    y[NQ + to + TRK_Z] += -dwx * ry
    return 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _check_state_bogie(y, aux, limits, climb_t, h, info):
    """`_check_layout` of the bogie topology (four wheelsets, eight wheels)."""
    return _check_layout(y, aux, limits, climb_t, h, info, BG_SPIN0, BG_ANGLES, BG_WS0, BG_TRK0, BG_NWS)


@njit(cache=True, error_model="numpy", _nrt=False)
def _jump6(y, o, nq, hc, dth, phi, dwx, dwy, dwz):
    """A six-DOF body at o (centre-of-mass height hc [m] above its frame's
    origin) after its frame's pitch jump dth [rad] and angular-velocity jump
    dw [rad/s] (as `_pitch_jump` and `_kink_jump` of the car body). Returns
    the lateral velocity jump [m/s]."""
    if dth != 0.0:
        ay, az = math.cos(phi), -math.sin(phi)
        x, y_, z = _rot_back(dth, phi, y[o], y[o + 1], hc + y[o + 2])
        y[o], y[o + 1], y[o + 2] = x, y_, z - hc
        x, y_, z = _rot_back(dth, phi, y[nq + o], y[nq + o + 1], y[nq + o + 2])
        y[nq + o], y[nq + o + 1], y[nq + o + 2] = x, y_, z
        y[o + 4] -= dth * ay
        y[o + 5] -= dth * az
        x, y_, z = _rot_back(dth, phi, y[nq + o + 3], y[nq + o + 4], y[nq + o + 5])
        y[nq + o + 3], y[nq + o + 4], y[nq + o + 5] = x, y_, z
    rx, ry, rz = y[o], y[o + 1], hc + y[o + 2]
    dvx = -(dwy * rz - dwz * ry)
    dvy = -(dwz * rx - dwx * rz)
    dvz = -(dwx * ry - dwy * rx)
    y[nq + o] += dvx
    y[nq + o + 1] += dvy
    y[nq + o + 2] += dvz
    y[nq + o + 3] -= dwx
    y[nq + o + 4] -= dwy
    y[nq + o + 5] -= dwz
    return dvy


@njit(cache=True, error_model="numpy", _nrt=False)
def _jump_ws(y, qo, to, nq, r0, dth, phi, dwx, dwy, dwz):
    """A wheelset at qo and its track mass at to after their frame's pitch
    jump and angular-velocity jump (as `_pitch_jump`, `_kink_jump`)."""
    if dth != 0.0:
        az = -math.sin(phi)
        _, y_, z = _rot_back(dth, phi, 0.0, y[qo + WS_Y], r0 + y[qo + WS_Z])
        y[qo + WS_Y], y[qo + WS_Z] = y_, z - r0
        _, y_, z = _rot_back(dth, phi, 0.0, y[nq + qo + WS_Y], y[nq + qo + WS_Z])
        y[nq + qo + WS_Y], y[nq + qo + WS_Z] = y_, z
        y[qo + WS_YAW] -= dth * az
        x, _, z = _rot_back(dth, phi, y[nq + qo + WS_ROLL], 0.0, y[nq + qo + WS_YAW])
        y[nq + qo + WS_ROLL], y[nq + qo + WS_YAW] = x, z
        _, y_, z = _rot_back(dth, phi, 0.0, y[to + TRK_Y], y[to + TRK_Z])
        y[to + TRK_Y], y[to + TRK_Z] = y_, z
        _, y_, z = _rot_back(dth, phi, 0.0, y[nq + to + TRK_Y], y[nq + to + TRK_Z])
        y[nq + to + TRK_Y], y[nq + to + TRK_Z] = y_, z
    ry, rz = y[qo + WS_Y], r0 + y[qo + WS_Z]
    y[nq + qo + WS_Y] += -(dwz * 0.0 - dwx * rz)
    y[nq + qo + WS_Z] += -(dwx * ry - dwy * 0.0)
    y[nq + qo + WS_ROLL] -= dwx
    y[nq + qo + WS_YAW] -= dwz
    ry, rz = y[to + TRK_Y], y[to + TRK_Z]
    y[nq + to + TRK_Y] += dwx * rz
    y[nq + to + TRK_Z] += -dwx * ry


@njit(cache=True, error_model="numpy", _nrt=False)
def _event_bogie(y, b, ev, p):
    """The jumps of event row ev (kink (8): dw (3), dtheta, phi, dv (3)) at frame b
    of the bogie topology (0 body, 1 / 2 bogie frames, 3 + k wheelset k).
    Returns the body's lateral velocity jump [m/s] (0 for another frame)."""
    nq = BG_NQ
    if b == 0:
        dvy = _jump6(y, 0, nq, p[P_HCG], ev[3], ev[4], ev[0], ev[1], ev[2])
        y[nq + B_X] += ev[5]                 # the frame origin's velocity turn (kinks: impulse; zero else),
        y[nq + B_Y] += ev[6]                 # as `_origin_jump` of the two-axle car
        y[nq + B_Z] += ev[7]
        return dvy + ev[6]
    if b < 3:
        o = BG_FR0 + FR_STRIDE * (b - 1)
        _jump6(y, o, nq, p[P_HF], ev[3], ev[4], ev[0], ev[1], ev[2])
        y[nq + o] += ev[5]
        y[nq + o + 1] += ev[6]
        y[nq + o + 2] += ev[7]
        return 0.0
    k = b - 3
    qo = BG_WS0 + WS_STRIDE * k
    _jump_ws(y, qo, BG_TRK0 + TRK_STRIDE * k, nq, p[P_R0], ev[3], ev[4], ev[0], ev[1], ev[2])
    y[nq + qo + WS_Y] += ev[6]
    y[nq + qo + WS_Z] += ev[7]
    return 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _origin_jump(y, b, dvx, dvy, dvz):
    """Relative velocities after the velocity of frame b's origin turns by (dvx, dvy, dvz) [m/s] where
    the centre line kinks (kinks: impulse; zero with pointwise; dv = v (Q^T e_x - e_x), the origin's velocity
    before the kink less its velocity after it, in the new axes), the absolute velocities kept: the body's
    (x, y, z) and the wheelset's (y, z; its x is its frame's) plus dv; the track masses' (the rail's
    deflection) unchanged. Returns the body's lateral velocity jump [m/s] (0 for a wheelset frame)."""
    if b == 0:
        y[NQ + B_X] += dvx
        y[NQ + B_Y] += dvy
        y[NQ + B_Z] += dvz
        return dvy
    qo = WS0 + WS_STRIDE * (b - 1)
    y[NQ + qo + WS_Y] += dvy
    y[NQ + qo + WS_Z] += dvz
    return 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _error_norm(y, K, e, ns, efac, h, atol_q, atol_u, rtol, ew):
    """(max scaled error of efac h |sum_i e_i k_i| (R5), the state component that holds it)."""
    err = 0.0
    iw = 0
    n = y.shape[0]
    nq = n // 2
    for i in range(n):
        sc = (atol_q if i < nq else atol_u) + rtol * abs(y[i])
        d = 0.0
        for j in range(ns):
            if e[j] != 0.0:
                d += e[j] * K[j * n + i]
        er = efac * h * abs(d) / sc * ew[i]
        if er > err:
            err = er
            iw = i
    return err, iw


# ----------------------------------------------------------------- the loop
# Why `rosenbrock` is one long function: it is the integrator's hot loop; the step
# state (step size, Jacobian age and factorisation, event pointer, running
# integrals) lives in its locals across iterations, and every piece that can
# stand alone (linear algebra, error norm, state checks, kink jumps,
# integrals) is a function of its own above.
@njit(cache=True, error_model="numpy")
def rosenbrock(y, t_end, model, ctl, tab, events, window, limits, store, outs):
    """Integrate the prepared system `model` with the method of table `tab`
    (`method_table`) from t = 0 to t_end [s] from state y (modified in
    place). Returns (status code, samples stored).

    Stores one sample (t, y, aux) per nominal step h0 when `store`; writes
    the qf_out slots QF_* (integrals over `window`, time reached, counts),
    info (the quantity and value that stopped a failed run) and diag
    (rejected steps per state component).
    """
    p, fdata, fs0, fds, gdata, ctab = model
    h0, jac_every, jac_stale, grow_max, atol_q, atol_u, rtol, h_min, ew = ctl
    ns, gamma, q_est, efac, ta, tc, tm, te, tct = tab
    ev_t, ev_body, ev_dw = events
    qf_lo, qf_hi, qf_rule = window
    parab = qf_rule > 0.5
    hist_t, hist_y, hist_aux, qf_out, info, diag = outs
    v = p[P_V]
    s0 = p[P_S0]
    bogie = p[P_TOPO] > 0.5
    n = y.shape[0]
    nq = n // 2
    naux = BG_NAUX if bogie else NAUX
    f0 = np.zeros(n)
    f1 = np.zeros(n)
    K = np.zeros(ns * n)                        # the stages k_1 .. k_s one after the other
    yt = np.zeros(n)
    ftmp = np.zeros(n)
    tmp = np.zeros(nq)
    aux = np.zeros(naux)
    aux1 = np.zeros(naux)
    wk = np.zeros(work_size(p))
    J = np.zeros((nq, n))
    M = np.zeros((nq, nq))
    GJ = np.zeros((nq, nq))                     # gh times J's position columns, with the factorisation
    piv = np.zeros(nq, dtype=np.int64)
    climb = np.zeros(2 * BG_NWS if bogie else 4)
    t = 0.0
    nst = 0
    iev = 0
    nev = ev_t.shape[0]
    h_fact = -1.0
    prev_s = 0.0
    prev_a = 0.0
    prev_f = 0.0
    prev_d = 0.0
    have_prev = False
    pp_s = 0.0                                  # the point before prev (qf_rule parabola)
    pp_a = 0.0
    pp_f = 0.0
    pp_d = 0.0
    have_pp = False
    q1 = 0.0
    q1a = 0.0
    q1d = 0.0
    qimp = 0.0
    status = 0
    age = -1
    njac = 0
    nrej = 0
    nrhs = 0
    nacc = 0
    nlu = 0
    inv_p = 1.0 / (q_est + 1.0)                 # the controller's exponent: h ~ err^(-1/(q+1))
    err_prev = 1.0
    h_cur = h0
    t_store = 0.0
    err = 0.0
    while t < t_end - 1e-12:
        h = h_cur
        if t + h > t_end:
            h = t_end - t
        if iev < nev and ev_t[iev] < t + h - 1e-12:
            h = ev_t[iev] - t                   # land on the next event
        bad = rhs(t, y, p, fdata, fs0, fds, gdata, ctab, f0, aux, wk)
        nrhs += 1
        if bad != 0:
            status = 3
            break
        s = s0 + v * t
        if store and nst < hist_t.shape[0] and t >= t_store - 1e-12:
            t_store = t + 0.999 * h0
            hist_t[nst] = t
            for i in range(n):
                hist_y[nst, i] = y[i]
            for i in range(naux):
                hist_aux[nst, i] = aux[i]
            nst += 1
        ac = abs(aux[AUX_YDD])
        af = abs(aux[AUX_AFELT])
        ad = abs(aux[AUX_ADYN])
        if have_prev and parab and have_pp:
            q1 += _seg_parabola(pp_s, prev_s, s, pp_a, prev_a, ac, qf_lo, qf_hi)
            q1a += _seg_parabola(pp_s, prev_s, s, pp_f, prev_f, af, qf_lo, qf_hi)
            q1d += _seg_parabola(pp_s, prev_s, s, pp_d, prev_d, ad, qf_lo, qf_hi)
        elif have_prev:
            q1 += _seg_integral(prev_s, s, prev_a, ac, qf_lo, qf_hi)
            q1a += _seg_integral(prev_s, s, prev_f, af, qf_lo, qf_hi)
            q1d += _seg_integral(prev_s, s, prev_d, ad, qf_lo, qf_hi)
        pp_s = prev_s
        pp_a = prev_a
        pp_f = prev_f
        pp_d = prev_d
        have_pp = have_prev and s > prev_s
        prev_s = s
        prev_a = ac
        prev_f = af
        prev_d = ad
        have_prev = True
        st = _check_state_bogie(y, aux, limits, climb, h, info) if bogie else _check_state(y, aux, limits, climb,
                                                                                          h, info)
        if st != 0:
            status = st
            break
        # --- one step, retried with a fresh Jacobian / smaller step (R5)
        at_y = True                             # wk holds the contact forces at y (the evaluation above)
        rejected = False
        while True:
            if age >= jac_every or age < 0:
                fd_jacobian(t, y, f0, model, J, yt, ftmp, aux1, wk, at_y)
                age = 0
                h_fact = -1.0
                njac += 1
            gh = gamma * h
            if h != h_fact:
                if build_W(J, gh, M, piv, GJ) != 0:
                    status = 1
                    info[0] = -1
                    break
                h_fact = h
                nlu += 1
            solve_W(GJ, gh, M, piv, f0, K, 0, tmp)
            for st in range(1, ns):
                _stage_state(y, h, ta, K, st, n, yt)
                bad = rhs(t + tct[st] * h, yt, p, fdata, fs0, fds, gdata, ctab, f1, aux1, wk)
                nrhs += 1
                at_y = False
                if bad != 0:
                    status = 3
                    break
                _stage_rhs(f1, tc, K, st, n)
                solve_W(GJ, gh, M, piv, f1, K, st * n, tmp)
            if status != 0:
                break
            err, iw = _error_norm(y, K, te, ns, efac, h, atol_q, atol_u, rtol, ew)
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
            # the standard controller for an estimate of order q: h ~ err^(-1/(q+1))
            if math.isfinite(err):
                fac = 0.9 / math.sqrt(err) if q_est == 1.0 else 0.9 * err ** (-inv_p)
            else:
                fac = 0.1
            h = max(min(0.5, max(0.1, fac)) * h, h_min)
            nrej += 1
            rejected = True
        if status != 0:
            break
        for i in range(n):
            acc = 0.0
            for j in range(ns):
                acc += tm[j] * h * K[j * n + i]
            y[i] += acc
            if not math.isfinite(y[i]):
                status = 3
        if status != 0:
            break
        nacc += 1
        age += 1
        if q_est == 1.0:                        # ROS2: the standard controller h ~ err^(-1/2)
            grow = 0.9 / math.sqrt(err) if err > 0.0 else 2.0
        else:
            # the PI controller of Hairer, Norsett & Wanner (I, IV.2: h ~ err_n^(-0.7/k) err_{n-1}^(0.4/k),
            # k = q + 1), no growth right after a rejected step
            e_n = err if err > 1e-10 else 1e-10
            grow = 0.9 * e_n ** (-0.7 * inv_p) * err_prev ** (0.4 * inv_p)
            if rejected:
                grow = min(grow, 1.0)
            err_prev = e_n
        h_cur = min(h0, h * min(grow_max, max(1.0, grow)))
        t += h
        if parab and iev < nev and ev_t[iev] <= t + 1e-12 and ev_body[iev] >= 0:
            # the integrand's left limit at a kink event (before its jumps): the step's segment ends on it, and the
            # next segment starts from the value after the jumps (evaluated at the top of the loop)
            rhs(t, y, p, fdata, fs0, fds, gdata, ctab, f1, aux1, wk)
            nrhs += 1
            se = s0 + v * t
            al, fl, dl = abs(aux1[AUX_YDD]), abs(aux1[AUX_AFELT]), abs(aux1[AUX_ADYN])
            if have_prev and have_pp:
                q1 += _seg_parabola(pp_s, prev_s, se, pp_a, prev_a, al, qf_lo, qf_hi)
                q1a += _seg_parabola(pp_s, prev_s, se, pp_f, prev_f, fl, qf_lo, qf_hi)
                q1d += _seg_parabola(pp_s, prev_s, se, pp_d, prev_d, dl, qf_lo, qf_hi)
            elif have_prev:
                q1 += _seg_integral(prev_s, se, prev_a, al, qf_lo, qf_hi)
                q1a += _seg_integral(prev_s, se, prev_f, fl, qf_lo, qf_hi)
                q1d += _seg_integral(prev_s, se, prev_d, dl, qf_lo, qf_hi)
            have_prev = False                   # the next segment starts after the jump
            have_pp = False
        # apply every event reached (kink impulses; breakpoints carry none)
        while iev < nev and ev_t[iev] <= t + 1e-12:
            b = ev_body[iev]
            if b >= 0:
                if bogie:
                    dvy = _event_bogie(y, b, ev_dw[iev], p)
                else:
                    _pitch_jump(y, b, ev_dw[iev, 3], ev_dw[iev, 4], p)
                    dvy = _kink_jump(y, b, ev_dw[iev, 0], ev_dw[iev, 1], ev_dw[iev, 2], p)
                    dvy += _origin_jump(y, b, ev_dw[iev, 5], ev_dw[iev, 6], ev_dw[iev, 7])
                sk = s0 + v * t
                if b == 0 and sk >= qf_lo and sk <= qf_hi:
                    qimp += v * abs(dvy)
                age = -1
            iev += 1
    qf_out[QF_REL] = q1
    qf_out[QF_FELT] = q1a
    qf_out[QF_IMPULSE] = qimp
    qf_out[QF_T] = t
    qf_out[QF_NJAC] = njac
    qf_out[QF_NREJ] = nrej
    qf_out[QF_DYN] = q1d
    qf_out[QF_NRHS] = nrhs
    qf_out[QF_NACC] = nacc
    qf_out[QF_NLU] = nlu
    return status, min(nst, hist_t.shape[0])
