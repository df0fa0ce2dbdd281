"""Routes (straight + transition curve + circular curve) and the kinematics of
track-based moving reference frames (Eqs. 9-22 of [1]).

Conventions (docs/INTERFACES.md): arc length s from the route start; the
track-plane frame of a body has x forward (track tangent), y lateral positive
to the LEFT, z up (normal to the track plane). sigma = +1 for a left-hand
curve, -1 for a right-hand curve; signed curvature kappa = sigma * k. The
outer rail rises by h; gamma = asin(h / s_rail) (Eq. 11); the track-plane roll
angle about +x is phi = -sigma * gamma.

Two descriptions of the frame motion are provided:

* `Route.frame_table` / `Route.frame_kinematics`: the exact angular velocity
  and acceleration of the track-plane frame R(s) = Rz(psi) Ry(theta) Rx(phi),
  heading psi' = kappa (the curvature law taken exactly, the paper's "first
  option" Eq. 2 for k), pitch theta = -atan(dz/ds) of the centre line
  z = h/2 (Eqs. 16-17), roll phi. This is what the vehicle model uses.
* `Route.paper_kinematics`: Eqs. (9)-(22) of [1] as printed (natural system,
  small-angle gamma = z/b, torsion by Eq. 19), and transformed to the
  track-plane system - for comparison and the tests.

References
----------
[1] Woznica P., Zboinski K., "Optimisation of polynomial railway transition
    curves of even degrees" (../shared/paper/), Eqs. (9)-(22).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit

from .constants import GRAVITY
from .curves import Parabola3, PolyCurve, Shape
from .geometry import GEO_D, GEO_R, GEO_STRIDE, NGEO, geometry_table

__all__ = [
    "Route",
    "RouteSpec",
    "FrameTable",
    "Kink",
    "Element",
    "interp_row",
    "grid_cell",
    "geometry_table",
    "NGEO", "GEO_STRIDE", "GEO_D", "GEO_R",
    "straight_route",
    "curve_route",
    "NCOL",
    "COL_A0X", "COL_A0Y", "COL_A0Z",
    "COL_WX", "COL_WY", "COL_WZ",
    "COL_EX", "COL_EY", "COL_EZ",
    "COL_GX", "COL_GY", "COL_GZ",
    "COL_KAPPA", "COL_PHI", "COL_DPHI",
]

(COL_A0X, COL_A0Y, COL_A0Z, COL_WX, COL_WY, COL_WZ, COL_EX, COL_EY, COL_EZ,
 COL_GX, COL_GY, COL_GZ, COL_KAPPA, COL_PHI, COL_DPHI) = range(15)
NCOL = 15

_HANDS = {"left": 1.0, "right": -1.0}

#: shapes whose dg is Horner's rule on their `horner` coefficients (these classes exactly: a subclass may override dg)
_HORNER_SHAPES = (PolyCurve, Parabola3)


@dataclass(frozen=True)
class FrameTable:
    """Frame kinematics sampled on a uniform arc-length grid s = s0 + j ds.

    `data[j, COL_*]` (see module constants): frame-origin acceleration
    [m/s^2], frame angular velocity [rad/s] and acceleration [rad/s^2],
    gravity [m/s^2], all resolved in the track-plane frame at s_j; signed
    curvature [1/m], roll angle phi [rad], dphi/ds [rad/m].
    """

    s0: float
    ds: float
    data: np.ndarray = field(repr=False)
    v: float = 0.0

    @property
    def s(self) -> np.ndarray:
        return self.s0 + self.ds * np.arange(self.data.shape[0])


@dataclass(frozen=True)
class Kink:
    """A jump of the ramp slope at arc length s [m]: dphi/ds jumps by `dphi`
    [rad/m]; the frame angular velocity jumps by v * domega_per_v [rad/s]
    (track-plane components); the frame's pitch theta = -atan(i / 2) (the
    centre line z = h/2 turns) jumps by `dtheta` [rad] there, about the axis
    (0, cos phi, -sin phi) of the frame, `phi` [rad] the cant angle at s."""

    s: float
    dphi: float
    domega_per_v: tuple
    dtheta: float = 0.0
    phi: float = 0.0


@dataclass(frozen=True)
class Element:
    """One element of a route's plan: kind "line" | "transition" | "arc",
    start s0 [m], length [m], law (the transition's normalised law in its
    running direction, x = 0 at s0: g rising 0 -> 1 on an entry,
    falling 1 -> 0 on an exit; None otherwise) and a name."""

    kind: str
    s0: float
    length: float
    law: object = None
    name: str = ""

    @property
    def s1(self) -> float:
        return self.s0 + self.length


@njit(cache=True, error_model="numpy")
def grid_cell(x, x0, dx, n):
    """Cell j and weight w of x on the uniform grid x0 + i dx, i = 0..n-1, for
    linear interpolation (1-w) f[j] + w f[j+1], clamped to the grid's ends."""
    u = (x - x0) / dx
    if u <= 0.0:
        return 0, 0.0
    if u >= n - 1:
        return n - 2, 1.0
    j = int(u)
    return j, u - j


@njit(cache=True, error_model="numpy", _nrt=False)
def interp_row(data, s0, ds, s, out):
    """Linear interpolation of one FrameTable row at arc length s into `out`
    (clamped to the table's ends)."""
    j, w = grid_cell(s, s0, ds, data.shape[0])
    for c in range(data.shape[1]):
        out[c] = (1.0 - w) * data[j, c] + w * data[j + 1, c]


@dataclass(frozen=True)
class Route:
    """Straight track + transition curve + circular curve.

    Parameters
    ----------
    shape : Shape
        Normalised curvature law g(x) of the transition curve.
    l0 : float
        Transition-curve length [m].
    R : float
        Circular-curve radius [m].
    H : float
        Superelevation (outer-rail rise) in the circular curve [m].
    hand : "left" | "right"
        Direction of the curve.
    l_st : float
        Length of the straight before the transition [m] (50 in [1]).
    l_cc : float
        Length of circular curve after the transition [m] (100 in [1]).
    s_rail : float
        Rail-centre spacing 2b [m] (1.5, Eq. 11).
    name : str
    """

    shape: Shape
    l0: float
    R: float
    H: float
    hand: str = "right"
    l_st: float = 50.0
    l_cc: float = 100.0
    s_rail: float = 1.5
    name: str = "route"

    def __post_init__(self):
        if self.hand not in _HANDS:
            raise ValueError(f"hand must be one of {sorted(_HANDS)}; got {self.hand!r}")
        for nm in ("l0", "R", "s_rail"):
            if not getattr(self, nm) > 0:
                raise ValueError(f"{nm} must be > 0; got {getattr(self, nm)!r}")
        for nm in ("l_st", "l_cc", "H"):
            if not getattr(self, nm) >= 0:
                raise ValueError(f"{nm} must be >= 0; got {getattr(self, nm)!r}")
        if self.H >= self.s_rail:
            raise ValueError(f"superelevation H={self.H} m must be below the rail spacing s_rail={self.s_rail} m")

    def with_shape(self, shape: Shape) -> "Route":
        """The same route with another transition shape."""
        return replace(self, shape=shape)

    # ------------------------------------------------------------- geometry
    @property
    def sigma(self) -> float:
        return _HANDS[self.hand]

    @property
    def length(self) -> float:
        return self.l_st + self.l0 + self.l_cc

    @property
    def tc_start(self) -> float:
        return self.l_st

    @property
    def tc_end(self) -> float:
        return self.l_st + self.l0

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Arc lengths [m] where the law changes element (TC start, TC end; a
        whole curve adds the exit's): events of a simulation, candidate kinks."""
        return (self.tc_start, self.tc_end)

    @property
    def transitions(self) -> dict[str, tuple[float, float]]:
        """{name: (start, end) [m]} of the route's transitions ("entry")."""
        return {"entry": (self.tc_start, self.tc_end)}

    def elements(self) -> list[Element]:
        """The plan's elements in order (`Element`): the straight (if l_st >
        0), the transition, the circular arc (if l_cc > 0)."""
        out = [Element("line", 0.0, float(self.l_st), None, "straight")] if self.l_st > 0 else []
        out.append(Element("transition", float(self.l_st), float(self.l0), self.shape, "entry"))
        if self.l_cc > 0:
            out.append(Element("arc", float(self.tc_end), float(self.l_cc), None, "circular arc"))
        return out

    def _g(self, s, order: int) -> np.ndarray:
        """d^order g/ds^order along the route (0 on the straight, 1 on the CC)."""
        return self.law_table(s, order + 1)[order]

    def law_table(self, s, n: int = 4) -> np.ndarray:
        """(n, *s.shape): d^k g/ds^k for k = 0..n-1 along the route (g = 0 on
        the straight and 1 on the CC, its derivatives 0 there); the shape is
        evaluated on the transition's points only."""
        s = np.asarray(s, dtype=float)
        coef = _horner_table(self.shape, n)
        if coef is not None:     # a polynomial law: one kernel, the same operations as below
            out = np.empty((n, s.size))
            _law_kernel(s.ravel(), float(self.l_st), float(self.l0), coef[0], coef[1],
                        np.array([float(self.l0**k) for k in range(n)]), out)
            return out.reshape((n,) + s.shape)
        return self.law_table_by_dg(s, n)

    def law_table_by_dg(self, s, n: int = 4) -> np.ndarray:
        """law_table from the shape's own dg on numpy arrays, for any shape (law_table's path for the shapes
        without Horner coefficients, and the reference of its polynomial kernel)."""
        s = np.asarray(s, dtype=float)
        x = ((s - self.l_st) / self.l0).ravel()
        # a point within rounding of the TC start or end is on it (a table node there takes the
        # transition's one-sided value whichever way l0 or l_st were rounded)
        x = np.where(np.abs(x) < 1e-12, 0.0, np.where(np.abs(x - 1.0) < 1e-12, 1.0, x))
        out = np.zeros((n, x.size))
        out[0][x > 1.0] = 1.0
        inside = (x >= 0.0) & (x <= 1.0)
        if np.any(inside):
            xi = x[inside]
            for k in range(n):
                out[k][inside] = np.asarray(self.shape.dg(xi, k), dtype=float) / self.l0**k
        return out.reshape((n,) + s.shape)

    def curvature(self, s) -> np.ndarray:
        """Signed curvature kappa = sigma g / R [1/m] (Eq. 2)."""
        return self.sigma * self._g(s, 0) / self.R

    def curvature_derivs(self, s):
        """(kappa, dkappa/ds, d2kappa/ds2) [1/m, 1/m^2, 1/m^3] (Eqs. 2, 21)."""
        c = self.sigma / self.R
        return tuple(c * self.law_table(s, 3))

    def superelevation(self, s) -> np.ndarray:
        """h = H g [m] (Eq. 3)."""
        return self.H * self._g(s, 0)

    def superelevation_derivs(self, s):
        """(h, i = dh/ds, di/ds, d2i/ds2) [m, -, 1/m, 1/m^2] (Eqs. 3, 4, 15, 20)."""
        return tuple(self.H * self.law_table(s, 4))

    def cant_derivs(self, s):
        """(phi, dphi/ds, d2phi/ds2): track-plane roll angle and its arc-length
        derivatives, phi = -sigma asin(h / s_rail) (Eq. 11, exact form)."""
        h, h1, h2, _ = self.superelevation_derivs(s)
        q = self.s_rail**2 - h**2
        gam = np.arcsin(h / self.s_rail)
        g1 = h1 / np.sqrt(q)
        g2 = h2 / np.sqrt(q) + h * h1**2 / q**1.5
        return -self.sigma * gam, -self.sigma * g1, -self.sigma * g2

    def cant(self, s) -> np.ndarray:
        return self.cant_derivs(s)[0]

    def centre_line(self, s, n_sub: int = 4) -> np.ndarray:
        """Horizontal centre line (x, y) [m] integrated from the heading
        psi = int kappa ds (l is arc length), and z = h/2 (Eq. 16);
        returns array (len(s), 3). s must be increasing."""
        s = np.asarray(s, dtype=float)
        fine = np.linspace(0.0, float(s.max()), max(2, int(np.ceil(s.max() / 0.05)) * n_sub + 1))
        k = self.curvature(fine)
        dl = np.diff(fine)
        psi = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * dl)])
        c, sn = np.cos(psi), np.sin(psi)
        x = np.concatenate([[0.0], np.cumsum(0.5 * (c[1:] + c[:-1]) * dl)])
        y = np.concatenate([[0.0], np.cumsum(0.5 * (sn[1:] + sn[:-1]) * dl)])
        return np.stack([np.interp(s, fine, x), np.interp(s, fine, y), 0.5 * self.superelevation(s)], axis=1)

    # ------------------------------------------------------ frame kinematics
    def frame_kinematics(self, s, v: float, a: float = 0.0) -> dict:
        """Exact kinematics of the track-plane frame at arc length s for speed
        v [m/s] and longitudinal acceleration a [m/s^2].

        The frame is R(s) = Rz(psi) Ry(theta) Rx(phi) with psi' = kappa,
        theta = -atan(z'), z = h/2. Its angular velocity in its own axes is

            omega = s_dot [phi' - psi' sin(theta),
                           theta' cos(phi) + psi' cos(theta) sin(phi),
                           -theta' sin(phi) + psi' cos(theta) cos(phi)],

        epsilon = d omega/dt = s_dot^2 d(omega/s_dot)/ds + a omega / s_dot,
        the origin acceleration a0 = (a, v omega_z, -v omega_y) (the frame's
        x axis is the tangent) and gravity R^T (0, 0, -g).

        Returns a dict of arrays: omega, eps, a0, grav (shape (len(s), 3)),
        kappa, phi, dphi.
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        data = self._frame_columns(s, v, a)
        return {"omega": data[:, COL_WX:COL_WZ + 1], "eps": data[:, COL_EX:COL_EZ + 1],
                "a0": data[:, COL_A0X:COL_A0Z + 1], "grav": data[:, COL_GX:COL_GZ + 1], "kappa": data[:, COL_KAPPA],
                "phi": data[:, COL_PHI], "dphi": data[:, COL_DPHI]}

    def _frame_columns(self, s, v: float, a: float) -> np.ndarray:
        """The FrameTable columns COL_* of `frame_kinematics` at the points s, (len(s), NCOL)."""
        gt = self.law_table(s, 4)
        data = np.empty((s.shape[0], NCOL))
        _frame_kernel(gt, self.sigma / self.R, self.H, self.s_rail, self.sigma, float(v), float(a), data)
        return data

    def frame_table(self, v: float, a: float = 0.0, ds: float = 0.01, s_max: float | None = None,
                    s_min: float = -20.0) -> FrameTable:
        """FrameTable of `frame_kinematics` on a uniform grid from s_min to
        s_max (default: route end + 20 m, so that bodies ahead of or behind
        the reference point stay on the table)."""
        if not ds > 0:
            raise ValueError(f"ds must be > 0; got {ds}")
        s_max = self.length + 20.0 if s_max is None else s_max
        n = int(np.ceil((s_max - s_min) / ds)) + 1
        s = s_min + ds * np.arange(n)
        data = self._frame_columns(s, v, a)
        return FrameTable(float(s_min), float(ds), np.ascontiguousarray(data), float(v))

    def kinks(self, rtol: float = 1e-6) -> list[Kink]:
        """Points where the frame angular velocity jumps: TC start and end
        where the ramp slope (g'(0), g'(1)) or the vertical curvature of the
        centre line (g''(0), g''(1)) is not continuous. A jump counts when it
        exceeds rtol times the largest ramp-induced roll rate per unit speed,
        H max|g'| / (l0 s_rail) ~ H / (l0 s_rail)."""
        tol = rtol * self.H / (self.l0 * self.s_rail) if self.H > 0 else rtol / self.R
        eps = 1e-9 * max(1.0, self.l0)
        bps = self.breakpoints
        pts = np.array([[s_k - eps, s_k + eps] for s_k in bps]).ravel()
        cols = self._frame_columns(pts, 1.0, 0.0)           # before / after each point, in one evaluation
        i_ = self.H * self.law_table(pts, 2)[1]
        phi_at = self.cant(np.array(bps))
        out = []
        for m, s_k in enumerate(bps):
            b, f = 2 * m, 2 * m + 1
            jump = cols[f, COL_WX:COL_WZ + 1] - cols[b, COL_WX:COL_WZ + 1]
            dphi = float(cols[f, COL_DPHI] - cols[b, COL_DPHI])
            dtheta = float(-np.arctan(0.5 * i_[f]) + np.arctan(0.5 * i_[b]))
            if np.max(np.abs(jump)) > tol:
                out.append(Kink(float(s_k), dphi, tuple(float(t) for t in jump), dtheta, float(phi_at[m])))
        return out

    # ------------------------------------------------ the paper's Eqs. 9-22
    def paper_kinematics(self, s, v: float, a: float = 0.0) -> dict:
        """Frame kinematics by Eqs. (9)-(22) of [1] as printed.

        Natural system (t, n, b): omega_t = d gamma/dt (Eq. 13), omega_n = 0,
        omega_b = v k (Eq. 9); eps_t = d2 gamma/dt2 (Eq. 14), eps_n = v k
        omega_t + v^2 tau k (Eq. 10), eps_b = a k + v^2 dk/dl (Eq. 22), with
        gamma = z/b = h/(2b) (Eqs. 11-12), tau from Eq. (19) (d3y/dl3 =
        i/(R H), Eq. 21; d3z/dl3 Eq. 20); tau k is evaluated as
        z''' - z'' y'''/k and set to 0 where k = 0 (the natural trihedral is
        undefined there).

        The track-plane components follow by the direction-cosine rotation
        through the cant: n = sigma y_h, b = sigma z_h (horizontal lateral and
        vertical axes), then a rotation by phi about the tangent.

        Returns dict: natural (t, n, b components, shape (len(s), 3) each for
        omega, eps) and track-plane omega_tp, eps_tp.
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        b = 0.5 * self.s_rail
        k = self._g(s, 0) / self.R  # Eq. 2 (unsigned)
        h, i, di, d2i = self.superelevation_derivs(s)
        y3 = self._g(s, 1) / self.R  # d3y/dl3 = dk/dl (= i/(R H), Eq. 21)
        z2 = 0.5 * di  # Eq. 17
        z3 = 0.5 * d2i  # Eq. 20
        with np.errstate(divide="ignore", invalid="ignore"):
            tau_k = np.where(k > 0, z3 - z2 * y3 / k, 0.0)  # tau k from Eq. 19
        w_t = v * i / (2 * b)  # Eq. 13
        w_b = v * k  # Eq. 9
        e_t = (a * i + v**2 * di) / (2 * b)  # Eq. 14
        e_n = v * k * w_t + v**2 * tau_k  # Eq. 10
        e_b = a * k + v**2 * y3  # Eq. 22
        zero = np.zeros_like(s)
        nat_w = np.stack([w_t, zero, w_b], axis=1)
        nat_e = np.stack([e_t, e_n, e_b], axis=1)
        phi = -self.sigma * h / (2 * b)  # small-angle cant, Eq. 11
        sg = self.sigma

        def to_tp(vec):
            # natural -> horizontal (x, y_h, z_h): t = x; n = sigma y_h; b = sigma z_h;
            # the paper's gamma turns about t so that the outer rail rises: about +x by -sigma gamma
            xh = -sg * vec[:, 0]
            yh = sg * vec[:, 1]
            zh = sg * vec[:, 2]
            cp, sp = np.cos(phi), np.sin(phi)
            return np.stack([xh, cp * yh + sp * zh, -sp * yh + cp * zh], axis=1)

        return {"omega_nat": nat_w, "eps_nat": nat_e, "omega_tp": to_tp(nat_w), "eps_tp": to_tp(nat_e)}


def _horner_table(shape, n: int):
    """(coefficients (n, m), first index (n,)) of the laws d^k g/dx^k, k < n, of a shape whose `dg` is Horner's rule
    on its `horner(k)` (PolyCurve, Parabola3; row k right-aligned), or None for any other shape."""
    if type(shape) not in _HORNER_SHAPES:
        return None
    rows = [np.asarray(shape.horner(k), dtype=float) for k in range(n)]
    m = max(r.size for r in rows)
    coef = np.zeros((n, m))
    first = np.empty(n, dtype=np.int64)
    for k, r in enumerate(rows):
        coef[k, m - r.size:] = r
        first[k] = m - r.size
    return coef, first


@njit(cache=True, error_model="numpy")
def _law_kernel(s, l_st, l0, coef, first, l0k, out):
    """`Route.law_table` of a polynomial law: x = (s - l_st) / l0 snapped to 0 and 1 within 1e-12, g = 0 before the
    TC, 1 after it (derivatives 0), and on it d^k g/ds^k = (Horner's rule on coef[k, first[k]:]) / l0^k. Horner's
    rule runs over all points at once (independent chains; the points off the TC are overwritten)."""
    n = s.shape[0]
    x = np.empty(n)
    for j in range(n):
        xj = (s[j] - l_st) / l0
        if abs(xj) < 1e-12:
            xj = 0.0
        elif abs(xj - 1.0) < 1e-12:
            xj = 1.0
        x[j] = xj
    val = np.empty(n)
    for k in range(out.shape[0]):
        i0 = first[k]
        c0 = coef[k, i0]
        for j in range(n):
            val[j] = c0
        for i in range(i0 + 1, coef.shape[1]):
            ci = coef[k, i]
            for j in range(n):
                val[j] = val[j] * x[j] + ci
        d = l0k[k]
        off = 0.0
        for j in range(n):
            xj = x[j]
            if xj >= 0.0 and xj <= 1.0:
                out[k, j] = val[j] / d
            else:
                out[k, j] = (1.0 if xj > 1.0 else 0.0) if k == 0 else off


@njit(cache=True, error_model="numpy")
def _frame_kernel(gt, c_kap, H, s_rail, sigma, v, a, out):
    """FrameTable columns COL_* of `Route.frame_kinematics` per point from the
    g derivatives gt (4, n) [1/m^k]: curvature c_kap g, superelevation H g,
    the exact cant phi = -sigma asin(h / s_rail) and pitch theta = -atan(h'/2).
    A point with the g derivatives of the one before (the straight, the
    circular curve) gets that point's row."""
    for j in range(gt.shape[1]):
        if j > 0 and gt[0, j] == gt[0, j - 1] and gt[1, j] == gt[1, j - 1] and gt[2, j] == gt[2, j - 1] \
                and gt[3, j] == gt[3, j - 1]:
            for c in range(out.shape[1]):
                out[j, c] = out[j - 1, c]
            continue
        kap, kap1 = c_kap * gt[0, j], c_kap * gt[1, j]
        h, h1, h2, h3 = H * gt[0, j], H * gt[1, j], H * gt[2, j], H * gt[3, j]
        q = s_rail * s_rail - h * h
        rq = math.sqrt(q)
        phi = -sigma * math.asin(h / s_rail)
        phi1 = -sigma * (h1 / rq)
        phi2 = -sigma * (h2 / rq + h * h1 * h1 / q**1.5)
        z1, z2, z3 = 0.5 * h1, 0.5 * h2, 0.5 * h3
        th = -math.atan(z1)
        th1 = -z2 / (1 + z1 * z1)
        th2 = -z3 / (1 + z1 * z1) + 2 * z1 * z2 * z2 / (1 + z1 * z1) ** 2
        sp, cp, st, ct = math.sin(phi), math.cos(phi), math.sin(th), math.cos(th)
        wx = phi1 - kap * st
        wy = th1 * cp + kap * ct * sp
        wz = -th1 * sp + kap * ct * cp
        dwx = phi2 - kap1 * st - kap * ct * th1
        dwy = th2 * cp - th1 * sp * phi1 + kap1 * ct * sp - kap * st * th1 * sp + kap * ct * cp * phi1
        dwz = -th2 * sp - th1 * cp * phi1 + kap1 * ct * cp - kap * st * th1 * cp - kap * ct * sp * phi1
        out[j, COL_WX], out[j, COL_WY], out[j, COL_WZ] = v * wx, v * wy, v * wz
        out[j, COL_EX] = v * v * dwx + a * wx
        out[j, COL_EY] = v * v * dwy + a * wy
        out[j, COL_EZ] = v * v * dwz + a * wz
        out[j, COL_A0X], out[j, COL_A0Y], out[j, COL_A0Z] = a, v * (v * wz), -v * (v * wy)
        out[j, COL_GX], out[j, COL_GY], out[j, COL_GZ] = GRAVITY * st, GRAVITY * (-ct * sp), GRAVITY * (-ct * cp)
        out[j, COL_KAPPA] = kap
        out[j, COL_PHI] = phi
        out[j, COL_DPHI] = phi1


@dataclass(frozen=True)
class RouteSpec:
    """A test route as configured in conf/route/<name>.yaml (PAPER-NOTES §5).

    Fields: name; number; degree [-] of the optimised polynomial; initial
    (the route's standard initial curve variant, Table 1); idz_runs (the
    demands optimised on it); v [m/s]; l0, R, H, l_st, l_cc, s_rail [m];
    hand ("left" | "right").
    """

    name: str
    number: int
    degree: int
    initial: str
    idz_runs: tuple[int, ...]
    v: float
    l0: float
    R: float
    H: float
    hand: str
    l_st: float
    l_cc: float
    s_rail: float

    def __post_init__(self):
        for nm, unit in (("v", "m/s"), ("l0", "m"), ("R", "m"), ("H", "m"), ("l_st", "m"), ("l_cc", "m"),
                         ("s_rail", "m")):
            val = getattr(self, nm)
            if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
                raise ValueError(f"route {self.name}: {nm} must be a finite number [{unit}]; got {val!r}")
        if not self.v > 0:
            raise ValueError(f"route {self.name}: speed v must be > 0 m/s; got {self.v}")
        if not (isinstance(self.degree, int) and self.degree >= 3):
            raise ValueError(f"route {self.name}: degree must be an integer >= 3; got {self.degree!r}")
        bad = [i for i in self.idz_runs if i not in (1, 2, 3)]
        if bad:
            raise ValueError(f"route {self.name}: idz_runs must hold demands 1, 2, 3 (PAPER-NOTES §2); got {bad}")
        from .curves import Parabola3
        try:                                   # the geometry checks of Route (l0, R, H, hand, ...)
            self.route(Parabola3())
        except ValueError as e:
            raise ValueError(f"route {self.name}: {e}") from None

    def route(self, shape: Shape) -> Route:
        """The Route of this spec with the given transition shape."""
        return Route(shape, self.l0, self.R, self.H, hand=self.hand, l_st=self.l_st, l_cc=self.l_cc,
                     s_rail=self.s_rail, name=self.name)


# ------------------------------------------------------------ simple routes
def straight_route(length: float) -> Route:
    """A straight track of `length` [m] (a Route with zero curvature)."""
    from .curves import Parabola3
    return Route(Parabola3(), l0=1.0, R=1e15, H=0.0, l_st=length, l_cc=0.0, name="straight")


def curve_route(R: float, H: float, *, l_st=50.0, l0=100.0, l_cc=400.0, hand="right", shape=None) -> Route:
    """Straight + transition (default: 6th-degree y1) + long circular curve:
    R [m] radius, H [m] superelevation, l_st, l0, l_cc [m] lengths."""
    from .curves import standard_curve
    shape = shape if shape is not None else standard_curve(6, "y1")
    return Route(shape, l0=l0, R=R, H=H, hand=hand, l_st=l_st, l_cc=l_cc, name=f"curve R={R:g}")
