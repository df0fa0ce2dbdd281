"""The fast set-up of a route's tables against the plain numpy formulation it replaces: the same arrays bit for
bit (frame orientations and centre line of the geometry grid, the law table), on the paper's routes, both hands,
random polynomial shapes, the baselines and odd plans."""
import math

import numpy as np
import pytest

from conftest import route_spec
from tcsim.curves import PolyCurve, Parabola3, baseline_shape, standard_curve
from tcsim.geometry import frame_rotations
from tcsim.track import Route


# the elementwise functions of the reference: the C library's, as the kernels call them (numpy's own loops equal
# them on a CPU without AVX-512; where numpy has SIMD versions of its own they may differ by an ulp)
_cos, _sin, _atan, _asin = (np.vectorize(f, otypes=[float]) for f in (math.cos, math.sin, math.atan, math.asin))


def _frame_rotations_numpy(route, s):
    """The orientations R = Rz(psi) Ry(theta) Rx(phi) and the centre line on the grid s by numpy's cumulative sums
    and element-wise functions (the reference)."""
    g0, g1 = route.law_table_by_dg(s, 2)
    kap = (route.sigma / route.R) * g0
    ds = np.diff(s)
    psi = np.concatenate([[0.0], np.cumsum(0.5 * (kap[1:] + kap[:-1]) * ds)])
    psi -= np.interp(0.0, s, psi) if s[0] < 0 else 0.0
    p = np.empty((s.shape[0], 3))
    start = route.centre_line(np.array([max(float(s[0]), 0.0)]))[0]
    c, sn = _cos(psi), _sin(psi)
    p[0, 0], p[0, 1] = (start[0] + min(float(s[0]), 0.0)), start[1]
    p[1:, 0] = p[0, 0] + np.cumsum(0.5 * (c[1:] + c[:-1]) * ds)
    p[1:, 1] = p[0, 1] + np.cumsum(0.5 * (sn[1:] + sn[:-1]) * ds)
    p[:, 2] = 0.5 * (route.H * g0)
    th = -_atan(0.5 * (route.H * g1))
    phi = -route.sigma * _asin(route.H * g0 / route.s_rail)
    ct, st, cp, sp = _cos(th), _sin(th), _cos(phi), _sin(phi)
    a00, a01, a02 = c * ct, -sn, c * st
    a10, a11, a12 = sn * ct, c, sn * st
    a20, a21, a22 = -st, np.zeros_like(st), ct
    R = np.empty((s.shape[0], 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 0, 2] = a00, a01 * cp + a02 * sp, -a01 * sp + a02 * cp
    R[:, 1, 0], R[:, 1, 1], R[:, 1, 2] = a10, a11 * cp + a12 * sp, -a11 * sp + a12 * cp
    R[:, 2, 0], R[:, 2, 1], R[:, 2, 2] = a20, a21 * cp + a22 * sp, -a21 * sp + a22 * cp
    return R, p


def _bits(a):
    a = np.ascontiguousarray(a)
    return a.shape, a.dtype, a.tobytes()


def _random_shape(rng):
    powers = rng.choice(np.arange(3, 13), size=rng.integers(1, 7), replace=False)
    return PolyCurve({int(p): float(rng.normal()) for p in powers}).normalised()


def _routes():
    rng = np.random.default_rng(2026)
    out = []
    for num in range(1, 7):
        spec = route_spec(num)
        for hand in ("left", "right"):
            for shape in (standard_curve(spec.degree, spec.initial), Parabola3(), _random_shape(rng)):
                out.append(Route(shape, spec.l0, spec.R, spec.H, hand=hand, l_st=spec.l_st, l_cc=spec.l_cc,
                                 s_rail=spec.s_rail, name=spec.name))
    for name in ("bloss", "cosine", "sine", "helmert", "viennese"):
        out.append(Route(baseline_shape(name), 91.3, 640.0, 0.125, hand="left", l_st=20.0, l_cc=35.0))
    for _ in range(6):   # odd plans: no straight, a short one, no cant, a rounding of l0 at the TC end
        l_st = float(rng.choice([0.0, 3.7, 50.0]))
        out.append(Route(_random_shape(rng), float(rng.uniform(20.0, 200.0)), float(rng.uniform(150.0, 4000.0)),
                         float(rng.choice([0.0, 0.06, 0.16])), hand=str(rng.choice(["left", "right"])), l_st=l_st,
                         l_cc=float(rng.uniform(0.0, 120.0))))
    out.append(Route(Parabola3(), 128 - 1.4e-14, 800.0, 0.15, l_st=12.5, l_cc=60.0))
    return out


@pytest.mark.parametrize("route", _routes(), ids=lambda r: f"{r.name}-{r.hand}-{type(r.shape).__name__}")
def test_geometry_grid_rotations_and_centre_line_bit_identical(route):
    rng = np.random.default_rng(abs(hash(repr(route))) % 2**32)
    for lo in (-27.43, 0.0, float(rng.uniform(0.5, 40.0))):
        for ds in (0.02, 0.013):
            s = np.arange(lo, route.length + 9.0, ds)
            R, p = frame_rotations(route, s)
            R0, p0 = _frame_rotations_numpy(route, s)
            assert _bits(R) == _bits(R0)
            assert _bits(p) == _bits(p0)


@pytest.mark.parametrize("route", _routes(), ids=lambda r: f"{r.name}-{r.hand}-{type(r.shape).__name__}")
def test_law_table_bit_identical(route):
    s = np.concatenate([np.arange(-21.3, route.length + 7.0, 0.0137),
                        [route.l_st, route.l_st + route.l0, route.l_st + route.l0 * (1 - 1e-13),
                         route.l_st * (1 + 1e-14) if route.l_st else 1e-300]])
    for n in (1, 2, 4, 5):
        assert _bits(route.law_table(s, n)) == _bits(route.law_table_by_dg(s, n))
    grid = s[:600].reshape(20, 30)
    assert _bits(route.law_table(grid, 3)) == _bits(route.law_table_by_dg(grid, 3))
