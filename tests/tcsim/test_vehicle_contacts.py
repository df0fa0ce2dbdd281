"""The right-hand side's contact-candidate screen (tcsim.vehicle.candidate_reach): a candidate it skips has no
elastic approach at any contact angle, so skipping it before its cos / sin changes no result."""
from __future__ import annotations

import math

import numpy as np

from tcsim.vehicle import approach, candidate_reach


def test_a_screened_candidate_has_no_approach_at_any_contact_angle():
    """Random poses, gaps and contact angles over the model's ranges, and gaps just beyond the bound: wherever
    gap > candidate_reach(...), `approach` is <= 0 for every angle; and the bound is tight (a gap a little below
    the largest approach admits an angle with pen > 0, and the bound is within sqrt(2) of it)."""
    rng = np.random.default_rng(11)
    tight = 0
    for _ in range(20000):
        r = rng.uniform(0.40, 0.52)
        yw = rng.uniform(-0.8, 0.8)
        dzc = rng.normal() * 10.0 ** rng.uniform(-7, -3)
        dphi = rng.normal() * 10.0 ** rng.uniform(-7, -3)
        roll = rng.uniform(-0.01, 0.01)
        cr, sr = math.cos(roll), math.sin(roll)
        reach = candidate_reach(r, yw, dzc, dphi, cr, sr)
        assert reach > 0.0
        sw = 1.0 if rng.random() < 0.5 else -1.0
        for gap in (reach * (1.0 + 1e-12), reach * rng.uniform(1.0, 3.0), reach + rng.uniform(0.0, 1e-3)):
            if gap <= reach:
                continue
            for dl in np.concatenate([rng.uniform(-1.3, 1.3, 8), [0.0, 1.2, -1.2]]):
                assert approach(gap, math.cos(dl), math.sin(dl), sw, r, yw, dzc, dphi, cr, sr) <= 0.0
        # tightness: the largest approach over the angles is at the normal along the deviation, hypot(dz_p, dy_c);
        # the bound is within sqrt(2) of it, and a gap just below that largest approach does penetrate there
        dyc = dphi * (r * cr - yw * sr)
        dzp = dzc + dphi * (yw * cr + r * sr)
        worst = math.hypot(dzp, dyc)
        assert worst <= reach <= math.sqrt(2.0) * worst * (1.0 + 1e-6)
        dl = math.atan2(sw * dyc, -dzp)
        if approach(0.999 * worst, math.cos(dl), math.sin(dl), sw, r, yw, dzc, dphi, cr, sr) > 0.0:
            tight += 1
    assert tight == 20000, tight


def test_the_screen_lets_nan_through():
    """A non-finite pose is never screened out (the state checks must see it)."""
    assert not (0.001 > candidate_reach(0.46, 0.75, float("nan"), 0.0, 1.0, 0.0))
