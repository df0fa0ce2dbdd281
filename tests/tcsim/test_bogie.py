"""The bogie car (topology "bogie", tcsim/params/vehicle/cooperrider.yaml): static loads, decay, mirror symmetry,
step-size convergence, quasi-static curving, critical speeds (docs/vehicles.md)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tcsim.constants import GRAVITY
from tcsim.simulate import simulate
from tcsim.stability import bisect, decay_from, hunting_amplitude
from tcsim.state import BOGIE, TWO_AXLE, W_Q, WS_Y, WS_YAW, layout_of
from tcsim.system import static_equilibrium, steady_state
from tcsim.track import curve_route

V_ROUTE = 24.26        # the lower of the paper's route speeds [m/s]


@pytest.fixture(scope="module")
def bogie():
    """The bogie car at the default solver set (the static, decay, curving and critical-speed checks, whose
    figures in docs/vehicles.md were measured so; each holds its own margin at the default tolerances)."""
    from tcsim import load_system
    return load_system("cooperrider", solver="default")


@pytest.fixture(scope="module")
def bogie_tight():
    """The bogie car as load_system gives it: with the solver set its parameter set selects (tcsim/params/solver/
    ros34pw2_stiff.yaml: at the default tolerances its stiff secondary yaw spring leaves QF1 on route 1 0.89 % off
    the reference)."""
    from tcsim import load_system
    from tcsim.parameters import parameter_set
    system = load_system("cooperrider")
    assert system.solver == parameter_set("solver", "ros34pw2_stiff")
    return system


@pytest.fixture(scope="module")
def reference():
    """{route: QF readings} of the bogie car's reference: ROS2 at a quarter of the default step with tight's
    tolerances / 100 (tcsim/params/solver/tight.yaml; the reference of `make bench`)."""
    from conftest import paper_route
    from tcsim import load_system
    tight = load_system("cooperrider", solver="tight")
    sol = tight.solver
    ref_sys = tight.with_solver(step=sol.step / 4, atol_q=sol.atol_q / 100, atol_u=sol.atol_u / 100,
                                rtol=sol.rtol / 100)
    out = {}
    for num in (1, 2, 5):
        route, v = paper_route(num)
        res = simulate(route, ref_sys, v=v, outputs="qf")
        assert res.ok
        out[num] = res.qf
    return out


def test_layouts_are_self_describing():
    for lay in (TWO_AXLE, BOGIE):
        assert len(set(lay.dof_names)) == lay.nq and len(set(lay.dof_labels)) == lay.nq
        assert lay.ny == 2 * lay.nq and len(lay.wheel_names) == 2 * lay.n_ws
        assert all(lay.group(lay.ws(k)) == "wheelset" and lay.group(lay.trk(k)) == "track"
                   for k in range(lay.n_ws))
        assert lay.dof_names[lay.spin0].endswith("spin")
    assert BOGIE.nq == 46 and TWO_AXLE.nq == 20
    assert [BOGIE.group(i) for i in range(6, 18)] == ["frame"] * 12
    # the wheelsets' frames in running order: a_b + a, a_b - a, -a_b + a, -a_b - a
    offs = [off(1.0, 5.0) for _, _, off in BOGIE.frames]
    assert offs == [0.0, 5.0, -5.0, 6.0, 4.0, -4.0, -6.0]


def test_config_builds_the_bogie_car(bogie):
    v = bogie.vehicle
    assert v.topology == "bogie" and layout_of(v) is BOGIE
    assert v.bogie.mass == 2918.0 and v.wheelset.mass == 1022.0 and v.suspension.a == 1.074
    with pytest.raises(ValueError, match="a_b"):
        dataclasses.replace(v, bogie=dataclasses.replace(v.bogie, a_b=0.5))
    with pytest.raises(ValueError, match="bogie.k_y"):
        dataclasses.replace(v.bogie, k_y=-1.0)


def test_static_wheel_loads_sum_to_the_weight(bogie):
    y = static_equilibrium(bogie, V_ROUTE)
    _, aux, bad = bogie.prepare_straight(V_ROUTE).rhs(0.0, y)
    assert bad == 0
    Q = np.array([aux[BOGIE.wheel(k, w) + W_Q] for k in range(4) for w in range(2)])
    W = bogie.vehicle.total_mass * GRAVITY
    assert abs(Q.sum() - W) / W < 1e-9
    # symmetric car on straight track: every wheel carries the nominal static load
    np.testing.assert_allclose(Q, bogie.vehicle.static_wheel_load(), rtol=1e-6)


def test_decay_from_1mm_below_the_critical_speed(bogie):
    m, status = decay_from(bogie, V_ROUTE, 1e-3)
    assert status == "ok" and m < 1e-3 / 3.0


@pytest.fixture(scope="module")
def route1_both_hands(bogie_tight):
    from conftest import paper_route
    (rr, v), (rl, _) = paper_route(1, hand="right"), paper_route(1, hand="left")
    a, b = simulate(rr, bogie_tight, v=v), simulate(rl, bogie_tight, v=v)
    assert a.ok and b.ok
    return rr, rl, v, a, b


def test_left_right_mirror_symmetry_of_the_right_hand_side(bogie, route1_both_hands):
    """The right-hand side in a left-hand curve at the mirrored state is the
    mirrored right-hand side in the right-hand curve (lateral DOFs y, roll,
    yaw flip, left and right wheels swap)."""
    rr, rl, v, a, _ = route1_both_hands
    lay = BOGIE
    flip = np.ones(lay.ny)
    lat = np.array(sorted(lay.lateral))
    flip[lat] = -1.0
    flip[lay.nq + lat] = -1.0
    swap = [1, 0, 3, 2, 5, 4, 7, 6]
    for s_at in (rr.tc_start + 30.0, rr.tc_end + 20.0):
        y = a["state"][np.argmin(np.abs(a.s - s_at))]
        fr, auxr, _ = bogie.prepare(rr, v, s_start=s_at).rhs(0.0, y)
        fl, auxl, _ = bogie.prepare(rl, v, s_start=s_at).rhs(0.0, flip * y)
        # the net accelerations of the stiff rows (wheelset z and roll, track z) are differences of forces of the
        # wheel load's size, and the contact table's look-up at +y and -y rounds differently: up to 2e-9 of the
        # static wheel load over the wheelset mass (9e-8 m/s^2 in the curve); a mirroring error would be of the forces' size
        scale = bogie.vehicle.static_wheel_load() / bogie.vehicle.wheelset.mass
        np.testing.assert_allclose(fl, flip * fr, rtol=1e-5, atol=1e-8 * scale)
        Qr = np.array([auxr[lay.wheel(k, w) + W_Q] for k in range(4) for w in range(2)])
        Ql = np.array([auxl[lay.wheel(k, w) + W_Q] for k in range(4) for w in range(2)])
        np.testing.assert_allclose(Ql, Qr[swap], rtol=1e-7, atol=1e-3)


def test_left_right_mirror_symmetry_of_the_route(route1_both_hands):
    """Route 1 right-hand against left-hand: the wheelsets' lateral histories mirror each other and the QF
    readings agree."""
    _, _, _, a, b = route1_both_hands
    # the histories: equal but for the rounding of the contact table's look-up at +-y, which the contact's
    # jumps amplify (the two-axle car: 0.4 um; here some 10 um of the 5 mm in the curve); the adaptive steps
    # of the two runs may differ, so they are compared at the same arc lengths
    scale = np.max(np.abs(a["y_ws"]))
    assert scale > 1e-3                                   # the curve moves the wheelsets
    inside = (a.s >= b.s[0]) & (a.s <= b.s[-1])
    assert inside.mean() > 0.99
    yb = np.column_stack([np.interp(a.s[inside], b.s, b["y_ws"][:, k]) for k in range(b["y_ws"].shape[1])])
    np.testing.assert_allclose(a["y_ws"][inside], -yb, rtol=0, atol=0.01 * scale)
    for q in ("QF1", "QF1a", "QF1d"):
        assert abs(a.qf[q] - b.qf[q]) <= 1e-3 * abs(a.qf[q])


@pytest.mark.parametrize("num", [1, 2, 5])
def test_step_size_convergence_below_half_a_percent(bogie_tight, reference, num):
    """The car at its own solver set against the 4x finer / 100x tighter ROS2 reference, on the bench's routes 1
    and 5 and on route 2, where ROS2 at tight's tolerances errs by 0.98 % in QF1 (docs/vehicles.md, Speed)."""
    from conftest import paper_route
    route, v = paper_route(num)
    res = simulate(route, bogie_tight, v=v, outputs="qf")
    assert res.ok
    for q in ("QF1", "QF1d"):
        assert abs(res.qf[q] - reference[num][q]) / abs(reference[num][q]) < 5e-3, (num, q)


@pytest.mark.parametrize("case", ["balanced", "deficiency"])
def test_quasi_static_curving_against_the_steady_state(bogie, case):
    """Long circular curve: every wheelset's lateral position (relative to
    its track mass) and angle of attack at the end of the simulation against
    the steady state of the equations in the curve (tcsim.system.steady_state:
    Newton on the right-hand side, no time integration, no transition)."""
    R, v = 1200.0, V_ROUTE
    H_bal = 1.5 * v * v / (GRAVITY * R)                  # balanced superelevation (rail spacing 1.5 m)
    H = H_bal if case == "balanced" else 0.4 * H_bal     # cant deficiency ~0.6 H_bal
    route = curve_route(R, H, l_st=50.0, l0=100.0, l_cc=300.0)
    res = simulate(route, bogie, v=v)
    assert res.ok
    s_c = route.length - 20.0
    prep = bogie.prepare(route, v, s_start=s_c, s_max=route.length)
    lay = prep.layout
    y_ss = steady_state(prep, static_equilibrium(bogie, v))
    y_end = res["state"][np.argmin(np.abs(res.s - s_c))]
    for k in range(lay.n_ws):
        yr_ss = y_ss[lay.ws(k) + WS_Y] - y_ss[lay.trk(k)]
        yr_sim = y_end[lay.ws(k) + WS_Y] - y_end[lay.trk(k)]
        assert abs(yr_sim - yr_ss) < 2e-5 + 0.02 * abs(yr_ss), (k, yr_sim, yr_ss)
        psi_ss, psi_sim = y_ss[lay.ws(k) + WS_YAW], y_end[lay.ws(k) + WS_YAW]
        assert abs(psi_sim - psi_ss) < 2e-5 + 0.02 * abs(psi_ss), (k, psi_sim, psi_ss)
    if case == "deficiency":   # the uncompensated lateral acceleration pushes the wheelsets outwards
        assert all(y_ss[lay.ws(k) + WS_Y] - y_ss[lay.trk(k)] != 0.0 for k in range(lay.n_ws))


def test_linear_and_non_linear_critical_speed(bogie):
    """The linear critical speed (least damped lateral mode crossing zero:
    34.5 m/s) and the non-linear one (the lowest speed at which a 5 mm start
    still moves more than 0.5 mm after 6 s: 32.2-32.3 m/s): hunting of
    Cooperrider's bogie is subcritical in every published bifurcation study
    of it (True & Kaas-Petersen 1983, True & Jensen 1994, Isaksen & True
    1997), so the non-linear critical speed may not lie above the linear one
    (by more than the bisection's 1 m/s). Both lie above the lower route speed
    (the car decays there). (Over 24 s the 5 mm start decays at 33 m/s and
    keeps a 2.6 mm limit cycle from 34.75 m/s: docs/vehicles.md.)"""
    from tcsim.modal import stability_sweep
    sw = stability_sweep(bogie, [20.0, 25.0, 30.0, 35.0])
    v_lin = sw["v_crit_linear"]
    assert V_ROUTE < v_lin < 35.0
    lo, hi = bisect(lambda v: hunting_amplitude(bogie, v, 0.005, 6.0)[0] > 5e-4, V_ROUTE, v_lin + 2.0, 1.0)
    assert V_ROUTE < hi <= v_lin + 1.0


# Cooperrider's wheel/rail pair in the published stability studies of his bogie: a conical wheel of conicity 0.05
# on knife-edge rails, the flange a stiff spring beyond a 9.1 mm clearance (Cooperrider 1972; Kaas-Petersen,
# Acta Mech. 61 (1986) 89-107; docs/vehicles.md). tcsim.vehicle.ConeContactTable is that pair (the flange as
# a 70 degree cone beyond the clearance; it does not enter the linearisation about the centred state).
CONE_LAMBDA, CONE_FLANGE_GAP = 0.05, 0.0091


def _cone_car(bogie, conicity):
    from tcsim.vehicle import ConeContactTable
    return bogie.replace(contact=ConeContactTable(conicity=conicity, r0=bogie.contact.params.r0,
                                                  b0=bogie.contact.params.b_tape, flange_gap=CONE_FLANGE_GAP))


def test_linear_critical_speed_on_the_conical_pair_scales_as_one_over_root_conicity(bogie):
    """On Cooperrider's conical pair the bogie car's linear critical speed (its bogies' hunting mode) follows
    the classical law of conventional bogies with stiff primary suspensions and large creep coefficients,
    v_crit proportional to 1 / sqrt(conicity) (Wickens, Int. J. Solids Struct. 1 (1965) 319-341): from
    conicity 0.05 to 0.1 within 5 %. The published linear critical speed of Cooperrider's bogie alone
    (its Hopf bifurcation at 68.66 m/s, body fixed, rigid track: bifurcation.de example exd10 after
    Kaas-Petersen 1986 and B. Hassard's 1999 worksheet) is checked against an independent computation and
    against this model reduced to the same assumptions in tests/tcsim/test_bogie_published.py; this car,
    66.0 m/s with the published suspension, differs from it by tcsim's wheel radius, contact spacing and
    Kalker creep, the spin creepage and gyroscopics, the car body and the flexible track (docs/vehicles.md)."""
    from tcsim.modal import stability_sweep
    grid = [20.0, 30.0, 40.0, 50.0, 60.0, 70.0]
    v = {}
    for lam in (CONE_LAMBDA, 2.0 * CONE_LAMBDA):
        sw = stability_sweep(_cone_car(bogie, lam), grid)
        v[lam] = sw["v_crit_linear"]
        k = int(np.argmax(sw["sigma_max"] > 0))
        assert sw["least"][k].group == "frame"           # the bogies' hunting mode, not the car body's
    assert 40.0 < v[CONE_LAMBDA] < 70.0
    assert v[CONE_LAMBDA] / v[2.0 * CONE_LAMBDA] == pytest.approx(math.sqrt(2.0), rel=0.05)
