"""Hertz theory of the normal contact of two elastic bodies (elliptical contact).

Two bodies touch at a point; near it the undeformed gap between them is

    h(x, y) = (A x^2 + B y^2) / 2                                    (1)

with x the rolling (longitudinal) direction and y the lateral one. A and B
[1/m] are the *principal relative curvatures*: the sums of the two surfaces'
principal curvatures in those directions (e.g. A = 1/r_wheel + 1/R_rail,x,
B = 1/R_wheel,y + 1/R_rail,y; convex positive). In Johnson's [2] notation
(h = A_J x^2 + B_J y^2) A_J = A/2, B_J = B/2; CONTACT's A1, B1 [5] (effective
radius 2/(A1 + B1)) are our A, B.
Both must be positive (a non-Hertzian, conformal contact has no ellipse).

Modulus: the contact modulus of Johnson [2, Sec. 4.2],

    1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2,  E* = E / (2 (1 - nu^2))  (2)

for identical materials, E = 2 G (1 + nu). `contact_modulus(G, nu)` gives it.

Exact solution [1, 2]: the contact ellipse has semi-axes a_maj >= b_min with
k = b_min/a_maj, e^2 = 1 - k^2, and, with K = K(e), E = E(e) the complete
elliptic integrals of the first and second kind and q = B_max/B_min >= 1 the
ratio of the larger to the smaller relative curvature (Johnson [2, Sec. 3.5
and 4.2], written with our A, B),

    q = (E/k^2 - K) / (K - E)                                         (3)
    m^3 = 2 (K - E)(1 + q) / (pi e^2),   n = k m,   r = 2 K / (pi m)   (4)
    a_maj = m c,  b_min = n c,  c = (3 N / (2 E* (A + B)))^(1/3)       (5)
    delta = r (3 N / (4 E*))^(2/3) ((A + B)/2)^(1/3)                   (6)

m, n are Hertz's coefficients as tabulated by Timoshenko and Goodier [3]
(against cos(theta) = |B - A| / (A + B) = (q - 1)/(q + 1)); r is the
approach coefficient (r = 1 for a circle). The major semi-axis lies along
the direction of the *smaller* curvature, so a (longitudinal) = a_maj when
A <= B. Inverting (6): N = K_H delta^1.5 with

    K_H = (4 E* / 3) r^(-3/2) ((A + B)/2)^(-1/2)                       (7)

which for a sphere of radius R on a plane is Hertz's N = (4/3) E* sqrt(R)
delta^1.5 [2, Sec. 4.2]. Equation numbers (n) refer to this docstring.

Two implementations: exact, vectorised numpy/scipy functions (`hertz_ab`,
`hertz_normal_force`, `hertz_penetration`, `hertz_coefficients`) that solve
(3) by bisection; and numba `@njit` functions with the suffix `_nb` for the
simulation's hot loop, which interpolate ln m, ln n, ln r tabulated against
ln q (uniform grid, q from 1 to Q_MAX; relative error < 1e-6, see tests).

References
----------
[1] H. Hertz, "Ueber die Beruehrung fester elastischer Koerper", J. reine
    angew. Math. 92 (1881) 156-171.
[2] K. L. Johnson, Contact Mechanics, Cambridge University Press, 1985,
    Sections 3.5 and 4.2.
[3] S. P. Timoshenko, J. N. Goodier, Theory of Elasticity, 2nd ed.,
    McGraw-Hill, 1951, Section 140 (table of m, n against theta).
[4] D. H. Cooper, "Hertzian contact-stress deformation coefficients",
    J. Appl. Mech. 36 (1969) 296-303.
[5] E. A. H. Vollebregt, CONTACT user guide (Hertzian options A1, B1).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.special import ellipe, ellipkm1

__all__ = [
    "Q_MAX",
    "contact_modulus",
    "hertz_coefficients",
    "hertz_ab",
    "hertz_normal_force",
    "hertz_penetration",
    "hertz_ab_nb",
    "hertz_normal_force_nb",
    "hertz_penetration_nb",
    "hertz_contact_nb",
]

#: Largest curvature ratio max(A,B)/min(A,B) handled (b/a ~ 1e-4 there).
Q_MAX = 1.0e6
_N_TABLE = 4097  # points of the ln q table for the numba functions


def contact_modulus(G, nu):
    """Contact modulus E* = E / (2 (1 - nu^2)), E = 2 G (1 + nu) (Eq. 2).

    Parameters
    ----------
    G : float
        Shear modulus of both bodies [Pa].
    nu : float
        Poisson's ratio of both bodies [-], 0 <= nu < 0.5.

    Returns
    -------
    float : E* [Pa] = G / (1 - nu).
    """
    if not G > 0.0:
        raise ValueError(f"shear modulus G must be > 0 Pa; got {G!r}")
    if not 0.0 <= nu < 0.5:
        raise ValueError(f"Poisson's ratio nu must lie in [0, 0.5); got {nu!r}")
    E = 2.0 * G * (1.0 + nu)
    return E / (2.0 * (1.0 - nu * nu))


# ----------------------------------------------------------------------------
# exact (vectorised) solution
# ----------------------------------------------------------------------------

def _ratio_of_k(k):
    """Curvature ratio q(k) of Eq. (3) for axis ratio k = b_min/a_maj in (0, 1)."""
    k2 = k * k
    K = ellipkm1(k2)          # K(m = 1 - k^2), accurate as k -> 0
    E = ellipe(1.0 - k2)
    return (E / k2 - K) / (K - E), K, E


def hertz_coefficients(q):
    """Hertz's coefficients m, n, r and the axis ratio k for curvature ratio q.

    Solves Eq. (3) for k = b_min / a_maj by bisection in ln k (60 halvings,
    relative accuracy ~1e-15) and evaluates Eq. (4).

    Parameters
    ----------
    q : float or array
        Ratio of the larger to the smaller principal relative curvature [-],
        1 <= q <= Q_MAX.

    Returns
    -------
    (m, n, r, k) : arrays shaped like q [-]. a_maj = m c, b_min = n c
        (Eq. 5), approach delta = r (3N/4E*)^(2/3) ((A+B)/2)^(1/3) (Eq. 6).
    """
    q = np.asarray(q, dtype=float)
    if np.any(~np.isfinite(q)) or np.any(q < 1.0) or np.any(q > Q_MAX):
        raise ValueError(f"curvature ratio q = max(A,B)/min(A,B) must lie in [1, {Q_MAX:g}]; "
                         f"got min {np.min(q)!r}, max {np.max(q)!r}")
    lo = np.full(q.shape, -30.0)   # ln k: q(k=e^-30) ~ 1e26 > Q_MAX
    hi = np.zeros(q.shape)         # ln k = 0: q = 1
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        with np.errstate(invalid="ignore", divide="ignore"):
            qm, _, _ = _ratio_of_k(np.exp(mid))
        big = qm > q               # q(k) decreases with k: root lies above mid
        lo = np.where(big, mid, lo)
        hi = np.where(big, hi, mid)
    k = np.exp(0.5 * (lo + hi))
    circle = q - 1.0 < 1e-12
    k = np.where(circle, 0.5, k)   # placeholder to keep the formulas finite
    k2 = k * k
    K = ellipkm1(k2)
    E = ellipe(1.0 - k2)
    e2 = (1.0 - k) * (1.0 + k)
    m = np.cbrt(2.0 * (K - E) * (1.0 + q) / (np.pi * e2))   # Eq. (4)
    n = k * m
    r = 2.0 * K / (np.pi * m)
    one = np.ones_like(q)
    m = np.where(circle, one, m)
    n = np.where(circle, one, n)
    r = np.where(circle, one, r)
    k = np.where(circle, one, k)
    return m, n, r, k


def _check_curvatures(A, B):
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if np.any(~(A > 0.0)) or np.any(~(B > 0.0)) or np.any(~np.isfinite(A)) or np.any(~np.isfinite(B)):
        raise ValueError("principal relative curvatures A, B must be finite and > 0 1/m "
                         f"(Hertz needs a convex gap); got A min {np.min(A)!r}, B min {np.min(B)!r}")
    return A, B


def _out(x):
    return float(x) if np.ndim(x) == 0 else x


def _check_modulus(E_star):
    E_star = np.asarray(E_star, dtype=float)
    if np.any(~(E_star > 0.0)):
        raise ValueError(f"contact modulus E_star must be > 0 Pa; got {np.min(E_star)!r}")
    return E_star


def hertz_ab(A, B, N, E_star):
    """Semi-axes of the Hertz contact ellipse (exact, vectorised), Eq. (5).

    Parameters
    ----------
    A, B : float or array
        Principal relative curvatures [1/m] in the rolling (x) and lateral
        (y) direction, Eq. (1); > 0.
    N : float or array
        Normal force [N], >= 0.
    E_star : float or array
        Contact modulus [Pa], Eq. (2).

    Returns
    -------
    (a, b) : semi-axes [m]; a along x (rolling), b along y (lateral).
    """
    A, B = _check_curvatures(A, B)
    E_star = _check_modulus(E_star)
    N = np.asarray(N, dtype=float)
    if np.any(~(N >= 0.0)):
        raise ValueError(f"normal force N must be >= 0 N; got {np.min(N)!r}")
    q = np.maximum(A, B) / np.minimum(A, B)
    m, n, _, _ = hertz_coefficients(q)
    c = np.cbrt(3.0 * N / (2.0 * E_star * (A + B)))        # Eq. (5)
    a = np.where(A <= B, m, n) * c
    b = np.where(A <= B, n, m) * c
    return _out(a), _out(b)


def hertz_penetration(A, B, N, E_star):
    """Elastic approach delta [m] of the two bodies under normal force N, Eq. (6).

    Parameters as `hertz_ab`. Returns delta [m] (>= 0).
    """
    A, B = _check_curvatures(A, B)
    E_star = _check_modulus(E_star)
    N = np.asarray(N, dtype=float)
    if np.any(~(N >= 0.0)):
        raise ValueError(f"normal force N must be >= 0 N; got {np.min(N)!r}")
    q = np.maximum(A, B) / np.minimum(A, B)
    _, _, r, _ = hertz_coefficients(q)
    delta = r * np.cbrt((3.0 * N / (4.0 * E_star)) ** 2 * 0.5 * (A + B))  # Eq. (6)
    return _out(delta)


def hertz_normal_force(A, B, penetration, E_star):
    """Normal force N = K_H delta^1.5 [N] from the approach delta, Eq. (7).

    Parameters
    ----------
    A, B : principal relative curvatures [1/m], > 0.
    penetration : float or array
        Elastic approach delta [m]; delta <= 0 (separation) gives N = 0.
    E_star : contact modulus [Pa].
    """
    A, B = _check_curvatures(A, B)
    E_star = _check_modulus(E_star)
    d = np.maximum(np.asarray(penetration, dtype=float), 0.0)
    q = np.maximum(A, B) / np.minimum(A, B)
    _, _, r, _ = hertz_coefficients(q)
    KH = (4.0 * E_star / 3.0) * r ** -1.5 / np.sqrt(0.5 * (A + B))     # Eq. (7)
    return _out(KH * d ** 1.5)


# ----------------------------------------------------------------------------
# numba versions: ln m, ln n, ln r tabulated on a uniform ln q grid
# ----------------------------------------------------------------------------

_U_MAX = math.log(Q_MAX)
_DU = _U_MAX / (_N_TABLE - 1)


def _build_table():
    u = np.linspace(0.0, _U_MAX, _N_TABLE)
    m, n, r, _ = hertz_coefficients(np.exp(u))
    tab = np.empty((_N_TABLE, 3))
    tab[:, 0] = np.log(m)
    tab[:, 1] = np.log(n)
    tab[:, 2] = np.log(r)
    return tab


_TABLE = _build_table()


@njit(cache=True, error_model="numpy")
def _coef_nb(A, B):
    """(m, n, r) for curvatures A, B > 0 by table look-up in ln(max/min)."""
    if not (A > 0.0 and B > 0.0):
        raise ValueError("hertz: principal relative curvatures A, B must be > 0 1/m")
    if A <= B:
        u = math.log(B / A)
    else:
        u = math.log(A / B)
    t = u / _DU
    i = int(t)
    if i >= _N_TABLE - 1:
        if u > _U_MAX * (1.0 + 1e-12):
            raise ValueError("hertz: curvature ratio max(A,B)/min(A,B) exceeds Q_MAX = 1e6")
        i = _N_TABLE - 2
    w = t - i
    lm = _TABLE[i, 0] + w * (_TABLE[i + 1, 0] - _TABLE[i, 0])
    ln_ = _TABLE[i, 1] + w * (_TABLE[i + 1, 1] - _TABLE[i, 1])
    lr = _TABLE[i, 2] + w * (_TABLE[i + 1, 2] - _TABLE[i, 2])
    return math.exp(lm), math.exp(ln_), math.exp(lr)


@njit(cache=True, error_model="numpy")
def hertz_ab_nb(A, B, N, E_star):
    """Numba version of `hertz_ab` (scalars): (a, b) [m] from A, B [1/m], N [N], E* [Pa]."""
    if N <= 0.0:
        return 0.0, 0.0
    m, n, r = _coef_nb(A, B)
    c = (3.0 * N / (2.0 * E_star * (A + B))) ** (1.0 / 3.0)          # Eq. (5)
    if A <= B:
        return m * c, n * c
    return n * c, m * c


@njit(cache=True, error_model="numpy")
def hertz_penetration_nb(A, B, N, E_star):
    """Numba version of `hertz_penetration`: delta [m] from N [N], Eq. (6)."""
    if N <= 0.0:
        return 0.0
    m, n, r = _coef_nb(A, B)
    f = 3.0 * N / (4.0 * E_star)
    return r * (f * f * 0.5 * (A + B)) ** (1.0 / 3.0)


@njit(cache=True, error_model="numpy")
def hertz_normal_force_nb(A, B, penetration, E_star):
    """Numba version of `hertz_normal_force`: N [N] from delta [m], Eq. (7)."""
    if penetration <= 0.0:
        return 0.0
    m, n, r = _coef_nb(A, B)
    KH = (4.0 * E_star / 3.0) / (r * math.sqrt(r * 0.5 * (A + B)))
    return KH * penetration * math.sqrt(penetration)


@njit(cache=True, error_model="numpy")
def hertz_contact_nb(A, B, penetration, E_star):
    """Normal force and ellipse from the approach in one look-up.

    Parameters
    ----------
    A, B : principal relative curvatures [1/m] (x rolling, y lateral), > 0.
    penetration : elastic approach delta [m]; <= 0 gives (0, 0, 0).
    E_star : contact modulus [Pa].

    Returns
    -------
    (N, a, b) : normal force [N] (Eq. 7), semi-axes [m] along x and y.
        From Eqs. (5)-(6): a_maj = m c, b_min = n c with
        c = (3N / (2E*(A+B)))^(1/3) = sqrt(delta / (r (A+B)/2)).
    """
    if penetration <= 0.0:
        return 0.0, 0.0, 0.0
    m, n, r = _coef_nb(A, B)
    h = 0.5 * (A + B)
    KH = (4.0 * E_star / 3.0) / (r * math.sqrt(r * h))
    N = KH * penetration * math.sqrt(penetration)
    # Eq. (6): (3N/4E*)^(2/3) = delta / (r h^(1/3)); Eq. (5): c^2 = (3N/(4E* h))^(2/3)
    c = math.sqrt(penetration / (r * h))
    if A <= B:
        return N, m * c, n * c
    return N, n * c, m * c
