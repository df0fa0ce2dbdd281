"""The Rosenbrock methods of tcsim.integrator: their tables against the order conditions (Hairer & Wanner,
Solving ODEs II, IV.7, Table 7.1; for the W-methods the conditions that hold for any Jacobian), their
stability at infinity, and the third-order option against the reference on the vehicle model."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tcsim.integrator import METHODS, method_table
from tcsim.parameters import parameter_set


def _classical(name):
    """(gamma, alpha (s, s), Gamma (s, s) with gamma on its diagonal, b, b^) recovered from the integrator's
    derivative form (W k_i = f(y + h sum a_ij k_j) + sum C_ij k_j, y1 = y + h sum m_i k_i): with
    U_i = gamma h k_i the transformed form of Hairer & Wanner (7.25) has a/gamma, C/gamma, m/gamma, and
    Gamma = (I/gamma - C/gamma)^-1, alpha = (a/gamma) Gamma, b = (m/gamma) Gamma."""
    ns, g, q, efac, a, C, m, e, c = method_table(name)
    s = int(ns)
    G = np.linalg.inv(np.eye(s) / g - C / g)
    alpha = (a / g) @ G
    b = (m / g) @ G
    bh = ((m - efac * e) / g) @ G
    return g, alpha, G, b, bh, c, q


def _conditions(g, alpha, G, b):
    """Residuals of the Rosenbrock order conditions up to order 3 (beta = alpha + Gamma) and of the two further
    order-2 / order-3 conditions of W-methods (any Jacobian): sum b_i alpha_i = 1/2, sum b_i alpha_ij alpha_j = 1/6."""
    one = np.ones(len(b))
    beta = alpha + G - g * np.eye(len(b))          # strictly lower: alpha_ij + gamma_ij
    al = alpha @ one
    bt = beta @ one
    return {
        "1": b.sum() - 1.0,
        "2": b @ bt - (0.5 - g),
        "3a": b @ al ** 2 - 1.0 / 3.0,
        "3b": b @ beta @ bt - (1.0 / 6.0 - g + g * g),
        "W2": b @ al - 0.5,
        "W3": b @ alpha @ al - 1.0 / 6.0,
    }


ORDER = {"ros2": (2, True, True), "ros34pw2": (3, True, True), "rodas3": (3, False, True), "ros3p": (3, False, False)}


@pytest.mark.parametrize("name", sorted(METHODS))
def test_tables_satisfy_the_order_conditions(name):
    order, w_method, l_stable = ORDER[name]
    g, alpha, G, b, bh, c, q = _classical(name)
    r = _conditions(g, alpha, G, b)
    need = ["1", "2"] + (["3a", "3b"] if order >= 3 else [])
    if w_method:
        need += ["W2"] + (["W3"] if order >= 3 else [])
    for k in need:
        assert abs(r[k]) < 1e-12, (name, k, r[k])
    # the embedded solution is of the estimate's order q, no higher: its next condition fails
    re = _conditions(g, alpha, G, bh)
    for k in (["1"] if q == 1 else ["1", "2"]):
        assert abs(re[k]) < 1e-12, (name, "embedded", k, re[k])
    nxt = ["2"] if q == 1 else ["3a", "3b"]
    assert max(abs(re[k]) for k in nxt) > 1e-3
    # the stage times are the alpha rows' sums
    assert np.allclose(c, alpha.sum(axis=1), atol=1e-14)
    # stability function at infinity: R(z) = 1 + z b^T (I - z B)^-1 1, B = alpha + Gamma
    z = -1e9
    B = alpha + G
    R = 1.0 + z * b @ np.linalg.solve(np.eye(len(b)) - z * B, np.ones(len(b)))
    if l_stable:
        assert abs(R) < 1e-6, (name, R)
    else:
        assert abs(R - (1.0 - math.sqrt(3.0))) < 1e-6   # ROS3P: R(inf) = 1 - sqrt(3) (Lang & Verwer)


def test_unknown_method_is_refused():
    """By the method table and by the solver settings (SolverParams; the Hydra overrides of the pipeline:
    tests/pipeline/engine/test_config.py)."""
    with pytest.raises(ValueError, match="solver.method must be one of"):
        method_table("rk4")
    solver = parameter_set("solver")
    with pytest.raises(ValueError, match="solver.method"):
        dataclasses.replace(solver, method="rk4")
    with pytest.raises(ValueError, match="solver.qf_rule"):
        dataclasses.replace(solver, qf_rule="simpson")


def test_ros34pw2_option_agrees_with_the_reference_in_fewer_evaluations():
    """solver=ros34pw2 (tcsim/params/solver/ros34pw2.yaml) on route 1's initial curve: every QF reading within 0.5 % of
    the bench's reference (ROS2 at a quarter of the default step, tolerances / 100), with at most 0.6x the
    right-hand sides of the default ROS2, and at most 0.6x its evaluations with the Jacobians' counted (14 full
    evaluations each: tcsim.integrator.fd_jacobian)."""
    from conftest import paper_route
    from tcsim import load_system
    from tcsim.simulate import simulate

    route, v = paper_route(1)
    base = load_system()
    sol = base.solver
    # the bench's reference (pipeline.bench.simulation.reference_system): ROS2 at a quarter of the default
    # step, tolerances / 100, the parabola rule
    reference = base.with_solver(method="ros2", step=sol.step / 4, atol_q=sol.atol_q / 100, atol_u=sol.atol_u / 100,
                                 rtol=sol.rtol / 100, qf_rule="parabola", error_fast_velocities="include",
                                 error_fast_weight=1.0)
    ref = simulate(route, reference, v=v, outputs="qf")
    r2 = simulate(route, base, v=v, outputs="qf")
    r3 = simulate(route, load_system(solver="ros34pw2"), v=v, outputs="qf")
    assert ref.ok and r2.ok and r3.ok
    for q in ("QF1", "QF1a", "QF1d"):
        assert abs(r3.qf[q] / ref.qf[q] - 1.0) < 5e-3, (q, r3.qf[q], ref.qf[q])
    assert r3.n_rhs < 0.6 * r2.n_rhs, (r3.n_rhs, r2.n_rhs)
    assert r3.n_rhs + 14 * r3.n_jac < 0.6 * (r2.n_rhs + 14 * r2.n_jac), (r3.n_rhs, r2.n_rhs, r3.n_jac, r2.n_jac)
    # ROS2 through the general kernel: one right-hand side at the start of each step and one per attempt of its
    # second stage (the retried ones included)
    assert r2.n_rhs == 2 * r2.n_accepted + r2.n_rejected


def test_reduced_W_solve_equals_the_dense_solve():
    """`build_W` / `solve_W` (the NQ x NQ reduction of W = I - gh J for the second-order structure dq/dt = u,
    with gh Kq kept from the factorisation) give k = W^-1 f of the full 2 NQ x 2 NQ W to rounding, for random
    Jacobians and right-hand sides (a wrong product or a stale GJ fails it)."""
    from tcsim.integrator import build_W, solve_W

    rng = np.random.default_rng(3)
    nq = 20
    for trial in range(5):
        J = rng.normal(size=(nq, 2 * nq)) * 10.0 ** rng.uniform(0, 4, size=(1, 2 * nq))
        gh = 10.0 ** rng.uniform(-4, -2)
        M, GJ, piv = np.zeros((nq, nq)), np.zeros((nq, nq)), np.zeros(nq, dtype=np.int64)
        assert build_W(J, gh, M, piv, GJ) == 0
        W = np.eye(2 * nq)
        W[:nq, nq:] -= gh * np.eye(nq)
        W[nq:, :] -= gh * J
        for _ in range(3):
            f = rng.normal(size=2 * nq)
            k = np.zeros(3 * 2 * nq)
            solve_W(GJ, gh, M, piv, f, k, 2 * nq, np.zeros(nq))
            want = np.linalg.solve(W, f)
            assert np.allclose(k[2 * nq:4 * nq], want, rtol=1e-9, atol=1e-12 * np.abs(want).max()), trial
            assert not k[:2 * nq].any() and not k[4 * nq:].any()     # only its own stage's slot is written


def test_a_repeated_route_reuses_its_cached_values_and_gives_the_same_result():
    """tcsim.system.route_cached (the route tables' cache, which the simulation's events use too): an equal route
    built anew hits its entry, another route or key does not; a simulation run again on an equal route gives the
    first run's QF values bit for bit."""
    from conftest import paper_route
    from tcsim import load_system
    from tcsim.simulate import simulate
    from tcsim.system import route_cached

    route, v = paper_route(3)
    built = []

    def build(tag):
        built.append(tag)
        return np.array([float(len(built))])

    first = route_cached("test-entry", route, (v,), lambda: build("a"))
    assert route_cached("test-entry", paper_route(3)[0], (v,), lambda: build("b")) is first
    other = route_cached("test-entry", paper_route(5)[0], (v,), lambda: build("c"))
    again = route_cached("test-entry", route, (1.1 * v,), lambda: build("d"))
    assert built == ["a", "c", "d"] and other is not first and again is not first
    sysm = load_system()
    s_end = route.tc_start + 20.0
    r1 = simulate(route, sysm, v=v, outputs="qf", s_end=s_end)
    r2 = simulate(paper_route(3)[0], sysm, v=v, outputs="qf", s_end=s_end)
    assert r1.ok and r2.qf == r1.qf and r2.n_rhs == r1.n_rhs
