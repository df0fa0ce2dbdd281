"""Frame-relative geometry (D3 of docs/dynamics.md): the pose of the wheelset frames relative to the
body frame along a route, from the exact track-plane frame orientation Rz(psi) Ry(theta) Rx(phi) and the
centre line (tcsim.track.Route: its law table `Route.law_table`, `centre_line`, R, H, sigma, s_rail)."""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["geometry_table", "frame_rotations", "NGEO", "GEO_STRIDE", "GEO_D", "GEO_R"]


# ----------------------------------------------- frame-relative geometry (D3)
# per wheelset k (0 leading at s + a, 1 trailing at s - a), at GEO_STRIDE k:
# origin d (3) of its frame in the body frame (GEO_D), then R (row-major 3x3,
# GEO_R): body-frame components of the wheelset frame's axes (v_body = R v_ws).
GEO_STRIDE = 12
GEO_D = 0
GEO_R = 3
NGEO = 2 * GEO_STRIDE


def frame_rotations(route, s):
    """Orientation R(s) = Rz(psi) Ry(theta) Rx(phi) of the track-plane frame
    (this module's conventions) and the centre-line position, shape (n,3,3), (n,3),
    on the increasing grid s: heading psi by the trapezoid of kappa along the grid
    (0 at s = 0, the straight before the TC), pitch theta = -atan(h'/2), roll
    phi = -sigma asin(h / s_rail), and the centre line from its point at the grid's
    start (`centre_line`; extended back linearly on the straight before s = 0), then
    the trapezoid of the heading along the grid, as centre_line integrates it."""
    s = np.ascontiguousarray(s, dtype=float)
    g0, g1 = route.law_table(s, 2)
    n = s.shape[0]
    psi = np.empty(n)
    _heading(g0, s, route.sigma / route.R, psi)
    if s[0] < 0:
        psi -= np.interp(0.0, s, psi)
    start = route.centre_line(np.array([max(float(s[0]), 0.0)]))[0]
    p = np.empty((n, 3))
    R = np.empty((n, 3, 3))
    _poses(psi, g0, g1, s, float(route.H), float(route.s_rail), float(route.sigma),
           float(start[0] + min(float(s[0]), 0.0)), float(start[1]), p, R)
    return R, p


@njit(cache=True, error_model="numpy")
def _heading(g0, s, c_kap, psi):
    """psi[0] = 0, psi[j] = the running sum of the trapezoids 0.5 (kappa_i + kappa_i+1) (s_i+1 - s_i),
    kappa = c_kap g0."""
    n = s.shape[0]
    psi[0] = 0.0
    if n < 2:
        return
    acc = 0.5 * (c_kap * g0[1] + c_kap * g0[0]) * (s[1] - s[0])
    psi[1] = acc
    for j in range(2, n):
        acc = acc + 0.5 * (c_kap * g0[j] + c_kap * g0[j - 1]) * (s[j] - s[j - 1])
        psi[j] = acc


@njit(cache=True, error_model="numpy")
def _same(a, b):
    """a and b the same float, the sign of a zero included."""
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


@njit(cache=True, error_model="numpy")
def _poses(psi, g0, g1, s, H, s_rail, sigma, p00, p01, p, R):
    """Centre line p (n, 3) from (p00, p01) by the trapezoid of (cos psi, sin psi) along s, z = h/2, and
    R[j] = Rz(psi_j) Ry(theta_j) Rx(phi_j) (n, 3, 3), theta = -atan(H g1 / 2), phi = -sigma asin(H g0 / s_rail).
    A point whose angle equals the one before's (the straight, the circular curve) reuses its cosine and sine."""
    n = psi.shape[0]
    cps, sps = math.cos(psi[0]), math.sin(psi[0])
    th = -math.atan(0.5 * (H * g1[0]))
    phi = -sigma * math.asin(H * g0[0] / s_rail)
    ct, st = math.cos(th), math.sin(th)
    cp, sp = math.cos(phi), math.sin(phi)
    p[0, 0], p[0, 1] = p00, p01
    cx, cy = 0.0, 0.0
    for j in range(n):
        if j > 0:
            c_prev, s_prev = cps, sps
            if not _same(psi[j], psi[j - 1]):
                cps, sps = math.cos(psi[j]), math.sin(psi[j])
            if j == 1:
                cx = 0.5 * (cps + c_prev) * (s[1] - s[0])
                cy = 0.5 * (sps + s_prev) * (s[1] - s[0])
            else:
                cx = cx + 0.5 * (cps + c_prev) * (s[j] - s[j - 1])
                cy = cy + 0.5 * (sps + s_prev) * (s[j] - s[j - 1])
            p[j, 0] = p00 + cx
            p[j, 1] = p01 + cy
            th_j = -math.atan(0.5 * (H * g1[j]))
            if not _same(th_j, th):
                th = th_j
                ct, st = math.cos(th), math.sin(th)
            phi_j = -sigma * math.asin(H * g0[j] / s_rail)
            if not _same(phi_j, phi):
                phi = phi_j
                cp, sp = math.cos(phi), math.sin(phi)
        p[j, 2] = 0.5 * (H * g0[j])
        # A = Rz Ry, then R = A Rx
        a00, a01, a02 = cps * ct, -sps, cps * st
        a10, a11, a12 = sps * ct, cps, sps * st
        a20, a21, a22 = -st, 0.0, ct
        R[j, 0, 0], R[j, 0, 1], R[j, 0, 2] = a00, a01 * cp + a02 * sp, -a01 * sp + a02 * cp
        R[j, 1, 0], R[j, 1, 1], R[j, 1, 2] = a10, a11 * cp + a12 * sp, -a11 * sp + a12 * cp
        R[j, 2, 0], R[j, 2, 1], R[j, 2, 2] = a20, a21 * cp + a22 * sp, -a21 * sp + a22 * cp


@njit(cache=True, error_model="numpy")
def _geometry_kernel(R, pg, lo, ds, s0, n, a, out):
    """(D3) relative pose of the wheelset frames at s +- a in the body frame
    at s = s0 + j ds: d = Rb^T (p_w - p_b), R_bw = Rb^T Rw (row-major), with
    R, pg on the grid lo + i ds (nearest rotation, linear position)."""
    m = R.shape[0]
    d = np.zeros(3)
    for j in range(n):
        s = s0 + ds * j
        ib = min(max(int(np.rint((s - lo) / ds)), 0), m - 1)
        tb = min(max((s - lo) / ds, 0.0), m - 1.000001)
        jb = int(tb)
        for k in range(2):
            off = a if k == 0 else -a
            iw = min(max(int(np.rint((s + off - lo) / ds)), 0), m - 1)
            # linear interpolation of the centre line (uniform grid)
            tw = min(max((s + off - lo) / ds, 0.0), m - 1.000001)
            jw = int(tw)
            for c in range(3):
                pb = pg[jb, c] + (tb - jb) * (pg[jb + 1, c] - pg[jb, c])
                pw = pg[jw, c] + (tw - jw) * (pg[jw + 1, c] - pg[jw, c])
                d[c] = pw - pb
            o = GEO_STRIDE * k
            for i in range(3):
                b0, b1, b2 = R[ib, 0, i], R[ib, 1, i], R[ib, 2, i]
                out[j, o + GEO_D + i] = b0 * d[0] + b1 * d[1] + b2 * d[2]
                for l in range(3):
                    out[j, o + GEO_R + 3 * i + l] = b0 * R[iw, 0, l] + b1 * R[iw, 1, l] + b2 * R[iw, 2, l]


def geometry_table(route, s0: float, ds: float, n: int, a: float) -> np.ndarray:
    """Pose of the wheelset frames (at s + a and s - a) relative to the body
    frame at s, on the grid s = s0 + j ds, shape (n, NGEO): (D3) of
    docs/dynamics.md, computed from the exact frame orientation
    Rz(psi) Ry(theta) Rx(phi) and the centre line of the route."""
    lo, hi = s0 - a - ds, s0 + ds * (n - 1) + a + ds
    sg = np.arange(lo, hi + 0.5 * ds, ds)
    Rg, pg = frame_rotations(route, sg)
    out = np.empty((n, NGEO))
    _geometry_kernel(Rg, pg, lo, ds, s0, n, a, out)
    return np.ascontiguousarray(out)
