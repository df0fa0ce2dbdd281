"""Transition-curve shapes: polynomial curves of any degree, standard curves,
geometric demands IDZ 1-3, minimum lengths and classic baseline shapes.

Every shape is described by its normalised curvature law

    g(x) = R k(l) = h(l) / H,        x = l / l0 in [0, 1],

with g(0) = 0 and g(1) = 1, and its derivatives with respect to x. The route
(tcsim.track) turns g into curvature, superelevation and frame kinematics.

Polynomial curves follow Eqs. (1)-(4) of [1]:

    y(l) = (l0^2 / R) sum_i A_i x^i                  (Eq. 1)
    k(l) = (1 / R)    sum_i i(i-1) A_i x^(i-2)      (Eq. 2)
    h(l) = H          sum_i i(i-1) A_i x^(i-2)      (Eq. 3)
    i(l) = (H / l0)   sum_i i(i-1)(i-2) A_i x^(i-3)  (Eq. 4)

References
----------
[1] Woznica P., Zboinski K., "Optimisation of polynomial railway transition
    curves of even degrees" (../shared/paper/).
[2] Koc W., Radomski R. (1985): minimum transition lengths (Table 3 of [1]).
[3] IFC 4.3, IfcTransitionCurveType / IfcClothoid ... IfcSineSpiral: the
    classic railway transition shapes (cosine, sine, Helmert, Viennese bend).
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Mapping, Protocol, Sequence

import numpy as np
from scipy.linalg import null_space

__all__ = [
    "Shape",
    "falling",
    "PolyCurve",
    "standard_curve",
    "Demand",
    "demand",
    "free_parameters",
    "min_length",
    "max_slope",
    "Parabola3",
    "Bloss",
    "Cosine",
    "Sine",
    "Helmert",
    "VienneseBend",
    "baseline_shape",
    "BASELINES",
]


class Shape(Protocol):
    """A normalised curvature law g(x) on [0, 1] with g(0) = 0, g(1) = 1."""

    name: str

    def dg(self, x, order: int = 0) -> np.ndarray:
        """d^order g / dx^order at x (vectorised); order 0..4."""

    def g(self, x) -> np.ndarray:
        """g(x) itself (same as dg(x, 0))."""


def falling(i: int, k: int) -> int:
    """Falling factorial i (i-1) ... (i-k+1)."""
    out = 1
    for j in range(k):
        out *= i - j
    return out


# --------------------------------------------------------------------------
# Polynomial curves
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class PolyCurve:
    """Polynomial transition curve y = (l0^2/R) sum A_i x^i, i = 3..n (Eq. 1).

    Parameters
    ----------
    coeffs : mapping power -> A_i [-]
        Powers must be integers >= 3. Values may be Fractions (exact) or floats.
    name : str
        Label used in legends and tables.
    """

    coeffs: Mapping[int, object]
    name: str = "polynomial"

    def __post_init__(self):
        clean = {}
        for p, a in dict(self.coeffs).items():
            if int(p) != p or p < 3:
                raise ValueError(f"polynomial powers must be integers >= 3 (lowest power is 3, so k(0) = 0); got {p}")
            clean[int(p)] = a
        if not clean:
            raise ValueError("a polynomial curve needs at least one term")
        object.__setattr__(self, "coeffs", dict(sorted(clean.items(), reverse=True)))

    @property
    def degree(self) -> int:
        return max(p for p, a in self.coeffs.items() if a != 0) if any(a != 0 for a in self.coeffs.values()) else max(self.coeffs)

    @property
    def powers(self) -> tuple[int, ...]:
        return tuple(self.coeffs)

    def vector(self, powers: Sequence[int] | None = None) -> np.ndarray:
        """Coefficients as floats over `powers` (default: own powers, descending)."""
        powers = self.powers if powers is None else powers
        return np.array([float(self.coeffs.get(p, 0)) for p in powers])

    def normalisation_sum(self):
        """sum i(i-1) A_i = g(1); 1 for a normalised curve."""
        return sum(falling(p, 2) * a for p, a in self.coeffs.items())

    def normalised(self) -> "PolyCurve":
        """A -> A': scale so that k(l0) = 1/R, h(l0) = H (sum i(i-1)A'_i = 1)."""
        s = self.normalisation_sum()
        if s == 0:
            raise ValueError("cannot normalise: sum i(i-1)A_i = 0 (the curve never reaches the circular-curve curvature)")
        return PolyCurve({p: a / s for p, a in self.coeffs.items()}, self.name)

    def _y_horner(self, order: int):
        """Coefficients of d^order Y/dx^order, highest power first (Horner's rule), or None where it is 0."""
        top = max(self.coeffs)
        if top < order:
            return None
        c = np.zeros(top - order + 1)          # c[m]: coefficient of x^m, highest power first for Horner
        for p, a in self.coeffs.items():
            if p >= order:
                c[top - p] = falling(p, order) * float(a)
        return c

    def horner(self, order: int = 0) -> np.ndarray:
        """Coefficients (highest power first) of the polynomial d^order g/dx^order: Horner's rule on them,
        v = c[0], then v = v x + c[m] for each further one, gives `dg(x, order)` bit for bit (tcsim.track's law
        table evaluates it so)."""
        if order < 0:
            raise ValueError(f"derivative order must be >= 0; got {order}")
        c = self._y_horner(order + 2)
        return np.zeros(1) if c is None else c

    def y_shape(self, x, order: int = 0) -> np.ndarray:
        """d^order/dx^order of Y(x) = sum A_i x^i (so y = l0^2/R * Y)."""
        x = np.asarray(x, dtype=float)
        c = self._y_horner(order)
        if c is None:
            return np.zeros_like(x)
        out = np.full_like(x, c[0])
        for cm in c[1:]:
            out *= x
            out += cm
        return out

    def dg(self, x, order: int = 0) -> np.ndarray:
        """d^order g/dx^order, g(x) = sum i(i-1) A_i x^(i-2) (Eqs. 2-4, 15, 20)."""
        if order < 0:
            raise ValueError(f"derivative order must be >= 0; got {order}")
        return self.y_shape(x, order + 2)

    def g(self, x) -> np.ndarray:
        return self.dg(x, 0)

    def exact_dg_at(self, x: Fraction | int, order: int = 0) -> Fraction:
        """Exact value of d^order g/dx^order at a rational x (Fractions)."""
        x = Fraction(x)
        tot = Fraction(0)
        for p, a in self.coeffs.items():
            k = order + 2
            if p - k < 0:
                continue
            tot += falling(p, k) * Fraction(a) * x ** (p - k)
        return tot

    def __str__(self) -> str:
        terms = " ".join(f"A{p}={a}" for p, a in self.coeffs.items())
        return f"{self.name}: {terms}"


def standard_curve(degree: int, variant: str) -> PolyCurve:
    """Standard (initial) curve of Table 1 of [1] for any degree, exact.

    The curvature slope of every standard curve is a beta-density
    (PAPER-NOTES §2):  g'(x) = x^a (1-x)^b / B(a+1, b+1),  a + b = n - 3,
    with a = (n-2)/2 ("y1") or (n-4)/2 ("y2") for even n and a = b = (n-3)/2
    ("y") for odd n (n = 3: the 3rd-degree parabola, n = 5: Bloss).

    Parameters
    ----------
    degree : int, >= 3
    variant : "y1" | "y2" (even degree) or "y" (odd degree)
    """
    n = int(degree)
    if n != degree or n < 3:
        raise ValueError(f"degree must be an integer >= 3; got {degree!r}")
    if n % 2 == 0:
        allowed = {"y1": (n - 2) // 2, "y2": (n - 4) // 2}
    else:
        allowed = {"y": (n - 3) // 2}
    if variant not in allowed:
        raise ValueError(f"degree {n} has standard curve(s) {sorted(allowed)}; got variant {variant!r}")
    a = allowed[variant]
    b = n - 3 - a
    # 1 / B(a+1, b+1) = (a+b+1)! / (a! b!)
    inv_beta = Fraction(math.factorial(a + b + 1), math.factorial(a) * math.factorial(b))
    coeffs: dict[int, Fraction] = {}
    for j in range(b + 1):
        m = a + j + 1  # power of x in g
        c = inv_beta * math.comb(b, j) * (-1) ** j / m
        coeffs[m + 2] = coeffs.get(m + 2, Fraction(0)) + c / ((m + 2) * (m + 1))
    return PolyCurve(coeffs, name=f"{variant} (n={n})")


# --------------------------------------------------------------------------
# Geometric demands IDZ 1-3
# --------------------------------------------------------------------------
_IDZ_LOWEST = {1: 3, 2: 4, 3: 5}
_IDZ_TEXT = {
    1: "k = 1/R at l0 only",
    2: "k'(0) = k'(l0) = 0 (tangent curvature and ramp at both ends)",
    3: "k' = k'' = 0 at both ends (tangent to second order)",
}


def free_parameters(degree: int, idz: int) -> int:
    """Number of free coefficients of (degree, IDZ): n-3, n-5, n-7 (PAPER-NOTES §3)."""
    if idz not in _IDZ_LOWEST:
        raise ValueError(f"IDZ must be 1, 2 or 3; got {idz!r}")
    return (degree - _IDZ_LOWEST[idz] + 1) - idz


@dataclass(frozen=True)
class Demand:
    """Geometric demand IDZ on a polynomial of degree n (PAPER-NOTES §3).

    The feasible set is {A : C A = d} over the kept powers, parametrised
    exactly as A = A0 + N p with N an orthonormal null-space basis of C.
    """

    degree: int
    idz: int
    powers: tuple[int, ...]
    C: np.ndarray = field(repr=False)
    d: np.ndarray = field(repr=False)
    A0: np.ndarray = field(repr=False)
    N: np.ndarray = field(repr=False)

    @property
    def n_free(self) -> int:
        return self.N.shape[1]

    @property
    def description(self) -> str:
        return _IDZ_TEXT[self.idz]

    def residuals(self, A) -> np.ndarray:
        """Constraint residuals C A - d of a coefficient vector over `powers`
        (or of a PolyCurve: terms outside the kept powers then count too):
        [normalisation - 1, g'(1), (g''(1)), and g'(0) = 6 A3, g''(0) = 24 A4
        for dropped terms]."""
        if isinstance(A, PolyCurve):
            if max(A.coeffs) > self.degree and any(float(a) != 0 for p, a in A.coeffs.items() if p > self.degree):
                raise ValueError(f"curve has terms above the demand's degree {self.degree}: {A}")
            allp = tuple(range(self.degree, 2, -1))
            full = A.vector(allp)
            end = _end_conditions(allp, self.idz) @ full - self.d
            # conditions at l = 0 for the dropped powers: g^(p-2)(0) = p! A_p = 0
            start = [math.factorial(p) * full[allp.index(p)] for p in range(3, _IDZ_LOWEST[self.idz])]
            return np.concatenate([end, np.array(start, dtype=float)])
        A = np.asarray(A, dtype=float)
        if A.shape != (len(self.powers),):
            raise ValueError(f"coefficient vector must have {len(self.powers)} entries (powers {self.powers}); got shape {A.shape}")
        return self.C @ A - self.d

    def from_free(self, p) -> np.ndarray:
        """A' = A0 + N p (always feasible)."""
        p = np.asarray(p, dtype=float)
        if p.shape != (self.n_free,):
            raise ValueError(f"expected {self.n_free} free parameters; got shape {p.shape}")
        return self.A0 + self.N @ p

    def to_free(self, A) -> np.ndarray:
        """Least-squares free parameters of A (exact if A is feasible)."""
        return self.N.T @ (np.asarray(A, dtype=float) - self.A0)

    def curve(self, A, name: str = "polynomial") -> PolyCurve:
        """PolyCurve from a coefficient vector over `powers`."""
        return PolyCurve(dict(zip(self.powers, map(float, A))), name=name)


def _end_conditions(powers: Sequence[int], idz: int) -> np.ndarray:
    rows = [[falling(p, 2) for p in powers]]  # g(1) = 1
    for k in range(1, idz):  # g^(k)(1) = 0 for k = 1 .. idz-1
        rows.append([falling(p, 2 + k) for p in powers])
    return np.array(rows, dtype=float)


def demand(degree: int, idz: int) -> Demand:
    """The geometric demand IDZ (1, 2, 3) for a polynomial of `degree`.

    Raises ValueError for infeasible pairs (fewer kept terms than conditions),
    e.g. degree 6 with IDZ 3.
    """
    n = int(degree)
    if n != degree or n < 3:
        raise ValueError(f"degree must be an integer >= 3; got {degree!r}")
    if idz not in _IDZ_LOWEST:
        raise ValueError(f"IDZ must be 1, 2 or 3; got {idz!r}")
    nf = free_parameters(n, idz)
    if nf < 0:
        lowest = _IDZ_LOWEST[idz]
        need = {1: 3, 2: 5, 3: 7}[idz]
        raise ValueError(
            f"IDZ={idz} needs degree >= {need} (it keeps A_n..A_{lowest} under {idz} condition(s), "
            f"leaving n-{need} free coefficients); got degree {n}"
        )
    powers = tuple(range(n, _IDZ_LOWEST[idz] - 1, -1))
    C = _end_conditions(powers, idz)
    d = np.zeros(C.shape[0])
    d[0] = 1.0
    A0 = np.linalg.lstsq(C, d, rcond=None)[0]
    N = null_space(C) if nf > 0 else np.zeros((len(powers), 0))
    return Demand(n, idz, powers, C, d, A0, N)


# --------------------------------------------------------------------------
# Baseline shapes (IFC 4.3 railway transition types)
# --------------------------------------------------------------------------
def _as_x(x) -> np.ndarray:
    return np.asarray(x, dtype=float)


@dataclass(frozen=True)
class Parabola3:
    """3rd-degree parabola (clothoid curvature law): g = x, g' = 1 (kinked ramp)."""

    name: str = "3rd-degree parabola"

    def dg(self, x, order: int = 0):
        x = _as_x(x)
        return x.copy() if order == 0 else (np.ones_like(x) if order == 1 else np.zeros_like(x))

    def horner(self, order: int = 0) -> np.ndarray:
        """Coefficients (highest power first) of d^order g/dx^order for Horner's rule (as PolyCurve.horner)."""
        if order < 0:
            raise ValueError(f"derivative order must be >= 0; got {order}")
        return np.array([1.0, 0.0]) if order == 0 else np.array([1.0 if order == 1 else 0.0])

    def g(self, x):
        return self.dg(x, 0)


@dataclass(frozen=True)
class Bloss:
    """Bloss curve: g = 3x^2 - 2x^3 (the 5th-degree standard curve)."""

    name: str = "Bloss"

    def dg(self, x, order: int = 0):
        x = _as_x(x)
        return [3 * x**2 - 2 * x**3, 6 * x - 6 * x**2, 6 - 12 * x, -12 + 0 * x, 0 * x][order] if order <= 4 else 0 * x

    def g(self, x):
        return self.dg(x, 0)


@dataclass(frozen=True)
class Cosine:
    """Cosine (half-wave) curve: g = (1 - cos(pi x)) / 2."""

    name: str = "cosine"

    def dg(self, x, order: int = 0):
        x = _as_x(x)
        if order == 0:
            return 0.5 * (1 - np.cos(np.pi * x))
        # d^k/dx^k of -cos(pi x)/2 = -(pi^k/2) cos(pi x + k pi/2)
        return -0.5 * np.pi**order * np.cos(np.pi * x + order * np.pi / 2)

    def g(self, x):
        return self.dg(x, 0)


@dataclass(frozen=True)
class Sine:
    """Sine curve (Klein): g = x - sin(2 pi x) / (2 pi)."""

    name: str = "sine"

    def dg(self, x, order: int = 0):
        x = _as_x(x)
        w = 2 * np.pi
        if order == 0:
            return x - np.sin(w * x) / w
        term = -(w ** (order - 1)) * np.sin(w * x + order * np.pi / 2)
        return (1.0 + term) if order == 1 else term

    def g(self, x):
        return self.dg(x, 0)


@dataclass(frozen=True)
class Helmert:
    """Helmert (Schramm) curve: two parabolic halves, g = 2x^2 (x <= 1/2),
    1 - 2(1-x)^2 (x > 1/2)."""

    name: str = "Helmert"

    def dg(self, x, order: int = 0):
        x = _as_x(x)
        first = x <= 0.5
        if order == 0:
            return np.where(first, 2 * x**2, 1 - 2 * (1 - x) ** 2)
        if order == 1:
            return np.where(first, 4 * x, 4 * (1 - x))
        if order == 2:
            return np.where(first, 4.0, -4.0) + 0 * x
        return np.zeros_like(x)

    def g(self, x):
        return self.dg(x, 0)


@dataclass(frozen=True)
class VienneseBend:
    """Viennese bend curvature law g = 35x^4 - 84x^5 + 70x^6 - 20x^7
    (g' = 140 x^3 (1-x)^3, the 9th-degree standard curve). The full Viennese
    bend also shifts the curve by the centre-of-gravity height times the cant
    change; that lateral correction is not modelled (ASSUMPTION)."""

    name: str = "Viennese bend"

    def dg(self, x, order: int = 0):
        return standard_curve(9, "y").dg(x, order)

    def g(self, x):
        return self.dg(x, 0)


BASELINES = {
    "parabola3": Parabola3,
    "bloss": Bloss,
    "cosine": Cosine,
    "sine": Sine,
    "helmert": Helmert,
    "viennese": VienneseBend,
}


def baseline_shape(name: str) -> Shape:
    """A baseline shape by name (one of BASELINES)."""
    try:
        return BASELINES[name]()
    except KeyError:
        raise ValueError(f"unknown baseline shape {name!r}; allowed: {sorted(BASELINES)}") from None


# --------------------------------------------------------------------------
# Minimum lengths (Table 3)
# --------------------------------------------------------------------------
def max_slope(shape: Shape, n: int = 20001) -> float:
    """max over [0, 1] of g'(x) (dense sampling refined by a bounded search)."""
    from scipy.optimize import minimize_scalar

    x = np.linspace(0.0, 1.0, n)
    d = shape.dg(x, 1)
    j = int(np.argmax(d))
    lo, hi = x[max(j - 1, 0)], x[min(j + 1, n - 1)]
    if hi > lo:
        r = minimize_scalar(lambda t: -float(shape.dg(np.array([t]), 1)[0]), bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-12})
        return max(float(d[j]), -float(r.fun))
    return float(d[j])


def min_length(shape: Shape, v: float, R: float, H: float, *, f: float, psi: float, s_rail: float,
               g: float) -> dict:
    """Minimum transition length by Koc & Radomski's rules (Table 3 of [1], PAPER-NOTES §4).

    Parameters
    ----------
    shape : Shape
    v : speed [m/s]; R : radius [m]; H : superelevation [m]
    f : admissible wheel rise speed on the ramp [m/s] (0.056 in [1])
    psi : admissible rate of change of unbalanced acceleration [m/s^3] (1.0)
    s_rail : rail-centre spacing [m] (1.5); g : gravity [m/s^2]

    Returns
    -------
    dict with l_f, l_psi, l_min [m], a_unb [m/s^2] and max_slope [-].
    """
    for name, val in (("v", v), ("R", R), ("f", f), ("psi", psi), ("s_rail", s_rail)):
        if not val > 0:
            raise ValueError(f"{name} must be > 0; got {val!r}")
    if H < 0:
        raise ValueError(f"H must be >= 0; got {H!r}")
    m = max_slope(shape)
    a_unb = v**2 / R - g * H / s_rail
    l_f = v * H * m / f
    l_psi = v * abs(a_unb) * m / psi
    return {"l_f": l_f, "l_psi": l_psi, "l_min": max(l_f, l_psi), "a_unb": a_unb, "max_slope": m}


# --------------------------------------------------------------------------
# Command line: plot curvature and ramp slope of any curve
# --------------------------------------------------------------------------
def parse_shape(spec: str) -> Shape:
    """'y1:8', 'y2:10', 'y:5', a baseline name, or 'poly:A6=-0.02,A5=0.05,...'."""
    if spec in BASELINES:
        return baseline_shape(spec)
    if spec.startswith("poly:"):
        coeffs = {}
        for item in spec[5:].split(","):
            k, _, val = item.partition("=")
            k = k.strip().upper()
            try:
                power, value = int(k[1:]), float(val)
            except ValueError:
                power = value = None
            if not k.startswith("A") or power is None:
                raise ValueError(f"polynomial term must look like A6=-0.02 (A<power>=<finite number>); got {item!r}")
            if not math.isfinite(value):
                raise ValueError(f"polynomial coefficient A{power} must be a finite number; got {val.strip()!r}")
            if power in coeffs:
                raise ValueError(f"polynomial term A{power} is given twice ({spec!r}); give each term once")
            coeffs[power] = value
        return PolyCurve(coeffs, name="polynomial").normalised()
    variant, _, deg = spec.partition(":")
    if variant in ("y1", "y2", "y") and deg.isdigit():
        return standard_curve(int(deg), variant)
    raise ValueError(
        f"cannot read curve {spec!r}; use y1:<n> / y2:<n> (even n), y:<n> (odd n), "
        f"poly:A6=..,A5=.. or one of {sorted(BASELINES)}"
    )


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m tcsim.curves",
        description="Plot curvature and superelevation-ramp slope of transition curves to a PNG.",
        epilog="Example: python -m tcsim.curves y1:8 y2:8 parabola3 --l0 134.75 --plot curves.png",
    )
    ap.add_argument("curves", nargs="+", help="y1:<n>, y2:<n> (even n), y:<n> (odd n), poly:A6=..,A5=..,... "
                    f"(normalised for you), or a baseline: {', '.join(sorted(BASELINES))}")
    ap.add_argument("--l0", type=float, default=100.0, help="transition length [m] (default 100)")
    ap.add_argument("--R", type=float, default=600.0, help="circular-curve radius [m] (default 600)")
    ap.add_argument("--H", type=float, default=0.15, help="superelevation at the TC end [m] (default 0.15)")
    ap.add_argument("--plot", required=True, help="output PNG path")
    args = ap.parse_args(argv)
    try:
        shapes = [parse_shape(c) for c in args.curves]
    except ValueError as e:
        ap.error(str(e))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    l = np.linspace(0.0, args.l0, 801)
    x = l / args.l0
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6.5), sharex=True)
    for sh, spec in zip(shapes, args.curves):
        a1.plot(l, sh.dg(x, 0) / args.R, label=spec)
        a2.plot(l, args.H * sh.dg(x, 1) / args.l0 * 1e3, label=spec)
    a1.set_ylabel("curvature k [1/m]")
    a2.set_ylabel("ramp slope i = dh/dl [mm/m]")
    a2.set_xlabel("distance along the transition curve l [m]")
    a1.set_title(f"Transition curves, l0 = {args.l0:g} m, R = {args.R:g} m, H = {args.H:g} m")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend()
    fig.tight_layout()
    fig.savefig(args.plot, dpi=120)
    print(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
