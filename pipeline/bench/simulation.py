"""`make bench`: simulation speed and accuracy of tcsim.simulate.

Runs in one process and prints a table:
 (a) median wall time of a QF-only route simulation (route 1 and route 5 with
     their initial curves) after a JIT warm-up, >= 5 runs each;
 (a') the same for the bogie car (vehicle=cooperrider, docs/vehicles.md), with its ratio to the
     two-axle car's median of the same run and its QF errors against its own reference;
 (b) relative QF1 error of the default solver settings against a reference
     of the same model at a 4x finer step and 100x tighter tolerances (and
     the error of every reading QF1, QF1a, QF1d, kinked parabola included);
 (c) the first stretch of route 1 through scipy.integrate.solve_ivp (LSODA,
     Radau, BDF; the median of 3 solves each) with the same numba right-hand
     side and tolerances, and the speed ratio to ROS2 on it (median of 5);
 (d) per-call times of the right-hand side, FASTSIM per contact, alone and in a
     batch of 4 (tcsim.creep.bench_fastsim)
     and the contact look-up (tcsim.contact.bench_lookup);
 (e) a profile of one simulation: per-call times of the right-hand side (with
     and without FASTSIM, with the contact forces reused), the Jacobian and the
     LU, measured along the route's own trajectory, times their counts;
 (f) every integrator option of --methods (tcsim/params/solver/<option>.yaml) beside the
     default: on the five cases (routes 1, 5 initial curves, the kinked parabola on
     routes 1, 3, 5) under both kink readings its accepted and rejected steps,
     right-hand sides, Jacobians and QF errors against one reference (ROS2 at a
     quarter of the default step, tolerances / 100, qf_rule parabola), its median
     route simulations and its speed-up against LSODA, BDF and Radau on (c)'s stretch;
 (g) with --batch N alone: a map-like batch of N QF-only simulations in this one process
     (9 shapes x transition lengths on the paper's curve at 25 m/s, each kinked route under
     both kink readings): simulations per CPU second, the throughput of one core.
Writes results/bench/bench.json (temporary name, then renamed).
"""
from __future__ import annotations

import argparse
import dataclasses as dc
import json
import time
from pathlib import Path

import numpy as np
from numba import njit

ROOT = Path(__file__).resolve().parents[2]


from tcsim.integrator import fd_jacobian, lu, lu_solve  # noqa: E402
from tcsim.simulate import simulate  # noqa: E402
from tcsim.state import NAUX, NQ, NY  # noqa: E402
from tcsim.system import static_equilibrium  # noqa: E402
from tcsim.state import WS0, WS_Y  # noqa: E402
from tcsim.vehicle import P_CREEP, WK_FLAG, accelerations, work_size  # noqa: E402


@njit(cache=True)
def _rhs_loop(n, y, p, fdata, fs0, fds, gdata, ctab, f, aux, wk):
    acc = 0.0
    for i in range(n):
        y[WS0 + WS_Y] = 1e-4 * ((i % 7) - 3)      # the leading wheelset across the tread
        accelerations(0.01 * (i % 100), y, p, fdata, fs0, fds, gdata, ctab, f, aux, wk)
        acc += f[NQ + WS0 + WS_Y]
    return acc


@njit(cache=True)
def _rhs_states(ts, Y, p, fdata, fs0, fds, gdata, ctab, f, aux, wk, reuse):
    """The right-hand side over a stored trajectory (t, states), optionally with
    the contact forces reused (the Jacobian's car-body columns)."""
    acc = 0.0
    for i in range(ts.shape[0]):
        wk[WK_FLAG] = 1.0 if reuse else 0.0
        accelerations(ts[i], Y[i], p, fdata, fs0, fds, gdata, ctab, f, aux, wk)
        acc += f[NQ + 1]
    wk[WK_FLAG] = 0.0
    return acc


@njit(cache=True)
def _lu_loop(n, J, M, piv, b):
    acc = 0.0
    for _ in range(n):
        for i in range(M.shape[0]):
            for j in range(M.shape[1]):
                M[i, j] = -0.003 * J[i, NQ + j] - 1e-5 * J[i, j]
            M[i, i] += 1.0
        lu(M, piv)
        for i in range(b.shape[0]):
            b[i] = 1.0
        lu_solve(M, piv, b)
        lu_solve(M, piv, b)
        acc += b[0]
    return acc


@njit(cache=True)
def _solve_loop(n, M, piv, b):
    acc = 0.0
    for _ in range(n):
        for i in range(b.shape[0]):
            b[i] = 1.0
        lu_solve(M, piv, b)
        acc += b[0]
    return acc


@njit(cache=True)
def _jac_loop(n, t, y, f0, model, J, ytmp, ftmp, aux, wk):
    for _ in range(n):
        fd_jacobian(t, y, f0, model, J, ytmp, ftmp, aux, wk, False)
    return J[0, 0]


def _profile(route, system, v):
    """Where the time of one QF-only simulation goes: per-call times of the
    pieces (measured along the route's own trajectory) times their counts in
    the run (accepted and rejected steps, Jacobians, factorisations)."""
    full = simulate(route, system, v=v)
    qf_run = simulate(route, system, v=v, outputs="qf")
    t0 = time.perf_counter()
    qf_run = simulate(route, system, v=v, outputs="qf")
    wall = time.perf_counter() - t0
    prep = system.prepare(route, v, s_start=float(full.s[0]))
    ts, Y = np.ascontiguousarray(full.t), np.ascontiguousarray(full["state"])
    f, aux, wk = np.zeros(NY), np.zeros(NAUX), np.zeros(work_size(prep.p))
    p_nocreep = prep.p.copy()
    p_nocreep[P_CREEP] = 0.0

    def per_call(p, reuse):
        _rhs_states(ts[:5], Y[:5], p, prep.fdata, prep.fs0, prep.fds, prep.gdata, prep.ctab, f, aux, wk, reuse)
        times = []
        for _ in range(5):
            t1 = time.perf_counter()
            _rhs_states(ts, Y, p, prep.fdata, prep.fs0, prep.fds, prep.gdata, prep.ctab, f, aux, wk, reuse)
            times.append((time.perf_counter() - t1) / len(ts))
        return float(np.median(times))

    rhs = per_call(prep.p, False)
    rhs_nocreep = per_call(p_nocreep, False)
    rhs_reuse = per_call(prep.p, True)
    J = prep.jacobian(float(ts[len(ts) // 2]), Y[len(ts) // 2])
    M, piv, b = np.zeros((NQ, NQ)), np.zeros(NQ, dtype=np.int64), np.zeros(NQ)
    _lu_loop(5, J, M, piv, b)
    t1 = time.perf_counter()
    _lu_loop(2000, J, M, piv, b)
    lu_s = (time.perf_counter() - t1) / 2000
    _solve_loop(5, M, piv, b)
    t1 = time.perf_counter()
    _solve_loop(20000, M, piv, b)
    solve_s = (time.perf_counter() - t1) / 20000
    y_mid, f_mid = Y[len(ts) // 2].copy(), prep.rhs(float(ts[len(ts) // 2]), Y[len(ts) // 2])[0]
    args = (float(ts[len(ts) // 2]), y_mid, f_mid, prep.arrays, np.zeros((NQ, NY)), np.zeros(NY), np.zeros(NY),
            np.zeros(NAUX), np.zeros(work_size(prep.p)))
    _jac_loop(2, *args)
    t1 = time.perf_counter()
    _jac_loop(200, *args)
    jac_s = (time.perf_counter() - t1) / 200
    steps, rej, njac = qf_run.n_accepted, qf_run.n_rejected, qf_run.n_jac
    n_rhs = qf_run.n_rhs                           # every stage of every step, accepted or rejected
    n_lu = qf_run.n_lu                             # new Jacobian or new step size
    n_solve = n_rhs                                # one pair of triangular solves per stage
    parts = {
        "steps: right-hand side (every stage)": n_rhs * rhs,
        "  of which FASTSIM (creep forces)": n_rhs * (rhs - rhs_nocreep),
        "finite-difference Jacobian": njac * jac_s,
        # a Jacobian: 13 full evaluations (the wheelset sides' columns in pairs; one more after a rejected
        # step) and 12 + 13 with the contact forces reused (the car body's columns; the body rows of each pair)
        "  of which evaluations with the contact forces reused": njac * 25 * rhs_reuse,
        "W matrix, LU and the solves": n_lu * (lu_s - 2 * solve_s) + n_solve * solve_s,
    }
    ts_setup = []
    for _ in range(5):
        t1 = time.perf_counter()
        system.prepare(route, v, s_start=float(full.s[0]))
        route.kinks()
        ts_setup.append(time.perf_counter() - t1)
    parts["set-up: frame and geometry tables, kinks (Python)"] = float(np.median(ts_setup))
    accounted = parts["steps: right-hand side (every stage)"] + parts["finite-difference Jacobian"] + \
        parts["W matrix, LU and the solves"] + parts["set-up: frame and geometry tables, kinks (Python)"]
    parts["rest (error control, events, QF integrals)"] = max(0.0, wall - accounted)
    return {"wall_s": wall, "accepted_steps": steps, "rejected_steps": rej, "jacobians": njac, "rhs_calls": n_rhs,
            "rhs_call_s": rhs, "rhs_call_no_creep_s": rhs_nocreep, "rhs_call_contact_reused_s": rhs_reuse,
            "jacobian_s": jac_s, "lu_and_solves_s": lu_s, "solve_s": solve_s, "factorisations": n_lu, "parts_s": parts,
            "parts_pct": {k: 100.0 * x / wall for k, x in parts.items()}}


def _time_sim(route, system, v, runs):
    simulate(route, system, v=v, outputs="qf")  # warm-up (JIT, equilibrium cache)
    ts, res = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        res = simulate(route, system, v=v, outputs="qf")
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), res


def scipy_run(route, system, v, s_from, s_to, method):
    """scipy solve_ivp (`method`) over the body-frame stretch [s_from, s_to] of
    the route with the same numba RHS and tolerances as ROS2; returns (wall s,
    QF1 over [TC start, s_to], status, number of output points)."""
    from scipy.integrate import solve_ivp
    from tcsim.quality import qf1
    sol = system.solver
    prep = system.prepare(route, v, s_start=s_from)
    y0 = static_equilibrium(system, v)
    f = np.zeros(NY)
    aux = np.zeros(NAUX)
    wk = np.zeros(work_size(prep.p))

    def fun(t, y):
        # contiguous: Radau and BDF pass strided views, which numba would compile a second specialisation
        # for inside the timed solve (4-5 s on a cold cache: the speed-up against Radau, the first, read 10x high)
        accelerations(t, np.ascontiguousarray(y), prep.p, prep.fdata, prep.fs0, prep.fds, prep.gdata, prep.ctab,
                      f, aux, wk)
        return f.copy()

    t_end = (s_to - s_from) / v
    t0 = time.perf_counter()
    sol_ = solve_ivp(fun, (0.0, t_end), y0, method=method, rtol=sol.rtol, atol=sol.atol_q, dense_output=False,
                     max_step=sol.step)
    wall = time.perf_counter() - t0
    ydd = np.array([fun(t, sol_.y[:, i])[NQ + 1] for i, t in enumerate(sol_.t)])
    s = s_from + v * sol_.t
    q = qf1(s, ydd, route.tc_start, min(s_to, s[-1]))
    return wall, q, sol_.status, len(sol_.t)


def _print(out, rows, rows_sp, wall_own, r_own, s_from, s_to, sol) -> None:
    """The bench's table on stdout."""
    prof = out["profile"]
    readings = tuple(out["qf_rel_err"])
    print(f"{'route':8s} {'median [s]':>11s} {'QF1':>10s} {'QF1 ref':>10s} {'rel err':>9s}  status")
    for key, med, q, qr, e, st in rows:
        print(f"{key:8s} {med:11.3f} {q:10.6f} {qr:10.6f} {e:9.2e}  {st}")
    print("QF1 error of the kinked 3rd-degree parabola (same reference): "
          + ", ".join(f"{k} {e:.2e}" for k, e in out["qf1_rel_err_parabola"].items()))
    print("largest QF error of each reading over these cases: "
          + ", ".join(f"{q} {max(out['qf_rel_err'][q].values()):.2e}" for q in readings))
    for method, wall_sp, n_sp, st_sp, q_sp in rows_sp:
        print(f"scipy {method} (route 1, s = {s_from:.0f}..{s_to:.0f} m): {wall_sp:.2f} s ({n_sp} points, status "
              f"{st_sp}); ROS2 same stretch {wall_own:.3f} s; speed-up {wall_sp / wall_own:.1f}x "
              f"(QF1 over TC start..{s_to:.0f} m: {method} {q_sp:.6f}, ROS2 {r_own.qf['QF1']:.6f})")
    print(f"profile of a QF-only route 1 simulation ({prof['wall_s'] * 1e3:.0f} ms; {prof['accepted_steps']} steps, "
          f"{prof['rejected_steps']} rejected, {prof['jacobians']} Jacobians, {prof['rhs_calls']} RHS calls):")
    for k, x in prof["parts_s"].items():
        print(f"  {k:55s} {x * 1e3:7.1f} ms  {prof['parts_pct'][k]:5.1f} %")
    print(f"RHS call {out['rhs_call_s'] * 1e6:.2f} us, FASTSIM {out['fastsim_call_s'] * 1e6:.3f} us a contact alone, "
          f"{out['fastsim_contact_in_batch_of_4_s'] * 1e6:.3f} us a contact in a batch of 4 "
          f"({sol.fastsim_nx}x{sol.fastsim_ny}), contact lookup {out['contact_lookup_s'] * 1e9:.1f} ns")


def _bench_bogie(load_system, paper_route, two_axle_median, readings, runs):
    """The bogie car (tcsim/params/vehicle/cooperrider.yaml, at its own solver set) on routes 1 and 5: its median against the
    two-axle car's of this run (two_axle_median {route key: s}), its QF errors against the 4x finer / 100x tighter
    reference of solver=tight (ROS2)."""
    bogie_out = {}
    bogie = load_system(["vehicle=cooperrider"])   # at the solver set it selects (ros34pw2_stiff.yaml)
    for num in (1, 5):
        route, v = paper_route(num)
        med, res = _time_sim(route, bogie, v, runs)
        rsys = load_system(["vehicle=cooperrider", "solver=tight"])   # the reference: ROS2, tight's step / 4, tol / 100
        bsol = rsys.solver
        ref = simulate(route, rsys.with_solver(step=bsol.step / 4, atol_q=bsol.atol_q / 100,
                                               atol_u=bsol.atol_u / 100, rtol=bsol.rtol / 100), v=v, outputs="qf")
        key = f"route{num}"
        bogie_out[key] = {"sim_median_s": med, "ratio_to_two_axle": med / two_axle_median[key],
                          "status": res.status,
                          "qf_rel_err": {q: abs(res.qf[q] - ref.qf[q]) / abs(ref.qf[q]) for q in readings},
                          "qf": {q: res.qf[q] for q in readings}}
        print(f"bogie car {key}: median {med:.3f} s ({bogie_out[key]['ratio_to_two_axle']:.2f}x the two-axle car), "
              + ", ".join(f"{q} err {e:.2e}" for q, e in bogie_out[key]["qf_rel_err"].items()) + f", {res.status}")
    return bogie_out


CASES = (("route1", 1, False), ("route5", 5, False), ("parabola_route1", 1, True), ("parabola_route3", 3, True),
         ("parabola_route5", 5, True))


def _case_route(paper_route, num, parabola):
    from tcsim.curves import Parabola3
    return paper_route(num, shape=Parabola3()) if parabola else paper_route(num)


def reference_system(system):
    """The reference of (f): ROS2 at a quarter of the default step, tolerances / 100, the parabola rule."""
    sol = system.solver
    return system.with_solver(method="ros2", step=sol.step / 4, atol_q=sol.atol_q / 100, atol_u=sol.atol_u / 100,
                              rtol=sol.rtol / 100, qf_rule="parabola", error_fast_velocities="include",
                              error_fast_weight=1.0)


def bench_methods(load_system, paper_route, options, runs, readings=("QF1", "QF1a", "QF1d"), ref_of=None):
    """(f): {option: {"method", "settings", reading: {case: counts, QF errors, median [s]}}} for the solver
    options `options` (tcsim/params/solver/<option>.yaml; "default" the default) under both kink readings, against the
    reference of the default (`reference_system`); ref_of {(kinks, case): SimResult} is filled and reused."""
    ref_of = {} if ref_of is None else ref_of
    base = load_system()
    out = {}
    for opt in options:
        sysm = load_system([] if opt == "default" else [f"solver={opt}"])
        res_opt = {"method": sysm.solver.method, "settings": dc.asdict(sysm.solver)}
        for kinks in ("impulse", "pointwise"):
            s_k = sysm.with_solver(kinks=kinks)
            ref_sys = reference_system(base.with_solver(kinks=kinks))
            rows = {}
            for key, num, par in CASES:
                route, v = _case_route(paper_route, num, par)
                if (kinks, key) not in ref_of:
                    ref_of[(kinks, key)] = simulate(route, ref_sys, v=v, outputs="qf")
                ref = ref_of[(kinks, key)]
                timed = not par and kinks == base.solver.kinks
                med, res = _time_sim(route, s_k, v, runs) if timed else (float("nan"), simulate(route, s_k, v=v,
                                                                                                outputs="qf"))
                rows[key] = {"status": res.status, "accepted": res.n_accepted, "rejected": res.n_rejected,
                             "rhs": res.n_rhs, "jacobians": res.n_jac, "sim_median_s": med,
                             "qf_rel_err": {q: (abs(res.qf[q] - ref.qf[q]) / abs(ref.qf[q]) if res.ok and ref.ok
                                                else float("nan")) for q in readings}}
            res_opt[kinks] = rows
        out[opt] = res_opt
    return out


def _print_methods(meth, base_opt="default") -> None:
    print("integrator options (f): max QF error over the 5 cases x 3 readings, counts summed over the cases, "
          "median simulation of routes 1 / 5 and its ratio to the default's")
    b = meth.get(base_opt)
    for opt, r in meth.items():
        for kinks in ("impulse", "pointwise"):
            rows = r[kinks]
            err = max(max(x["qf_rel_err"].values()) for x in rows.values())
            tot = {k: sum(x[k] for x in rows.values()) for k in ("accepted", "rejected", "rhs", "jacobians")}
            med = [rows[k]["sim_median_s"] for k in ("route1", "route5")]
            line = (f"  {opt:10s} {r['method']:9s} {kinks:9s} QF err {100 * err:5.2f} %  steps {tot['accepted']:6d} "
                    f"rejected {tot['rejected']:5d} RHS {tot['rhs']:6d} Jacobians {tot['jacobians']:4d}")
            if not any(np.isnan(med)):
                line += f"  route 1 / 5 {med[0] * 1e3:.1f} / {med[1] * 1e3:.1f} ms"
                if b is not None and opt != base_opt:
                    bm = [b[kinks][k]["sim_median_s"] for k in ("route1", "route5")]
                    line += f" ({med[0] / bm[0]:.2f}x / {med[1] / bm[1]:.2f}x)"
            print(line)


BATCH_SHAPES = ("parabola3", "bloss", "cosine", "y1:6", "y2:6", "y1:8", "y2:8", "y1:10", "y2:10")


def batch_throughput(load_system, n: int, overrides=()) -> dict:
    """(g): n QF-only simulations of a map-like batch (`BATCH_SHAPES` x 40 lengths 60-180 m on R = 600 m,
    H = 0.15 m at 25 m/s; a kinked route under both kink readings, a smooth one once, as pipeline.map does)
    after one warm-up simulation: {simulations, cpu_s, wall_s, sims_per_cpu_s}."""
    from tcsim.curves import parse_shape
    from tcsim.track import Route

    systems = {k: load_system(list(overrides) + [f"solver.kinks={k}"]) for k in ("impulse", "pointwise")}
    simulate(Route(parse_shape("y1:8"), 100.0, 600.0, 0.15), systems["impulse"], v=25.0, outputs="qf")
    c0, t0, done = time.process_time(), time.perf_counter(), 0
    for l0 in np.linspace(60.0, 180.0, 40):
        for spec in BATCH_SHAPES:
            route = Route(parse_shape(spec), float(l0), 600.0, 0.15, hand="right", l_st=50.0, l_cc=100.0,
                          s_rail=1.5)
            for k in ("impulse", "pointwise") if route.kinks() else ("impulse",):
                if done < n:
                    simulate(route, systems[k], v=25.0, outputs="qf")
                    done += 1
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    return {"simulations": done, "cpu_s": cpu, "wall_s": wall, "sims_per_cpu_s": done / cpu}


def _per_call(system, route, v) -> dict:
    """(d): per-call times of the right-hand side, FASTSIM (alone, and per contact in a batch of 4 as the
    right-hand side's 4-5 contacts share one call: tcsim.creep.fastsim_batch) and the contact look-up."""
    from tcsim import contact as C
    from tcsim import creep

    sol = system.solver
    prep = system.prepare(route, v)
    y = static_equilibrium(system, v)
    f, aux, wk = np.zeros(NY), np.zeros(NAUX), np.zeros(work_size(prep.p))
    args_ = (y.copy(), prep.p, prep.fdata, prep.fs0, prep.fds, prep.gdata, prep.ctab, f, aux, wk)
    _rhs_loop(10, *args_)
    n = 20000
    t0 = time.perf_counter()
    _rhs_loop(n, *args_)
    return {"rhs_call_s": (time.perf_counter() - t0) / n,
            "fastsim_call_s": creep.bench_fastsim(nx=sol.fastsim_nx, ny=sol.fastsim_ny),
            "fastsim_contact_in_batch_of_4_s": creep.bench_fastsim(nx=sol.fastsim_nx, ny=sol.fastsim_ny, batch=4),
            "contact_lookup_s": C.bench_lookup(system.contact)}


def _stretch_time(route, system, v, s_to, win) -> float:
    """Median of 5 QF-only simulations of (c)'s stretch (after one untimed)."""
    simulate(route, system, v=v, outputs="qf", s_end=s_to, qf_window=win)
    walls = []
    for _ in range(5):
        t0 = time.perf_counter()
        simulate(route, system, v=v, outputs="qf", s_end=s_to, qf_window=win)
        walls.append(time.perf_counter() - t0)
    return float(np.median(walls))


def _print_options(out, options, own) -> None:
    """(f) on stdout: each option's speed-ups against scipy, its profile, the table of the methods."""
    for opt in options:
        print(f"{opt}: speed-up on (c)'s stretch ({own[opt]:.3f} s) against LSODA "
              f"{out['speedup_vs_lsoda_by_option'][opt]:.1f}x, BDF {out['speedup_vs_bdf_by_option'][opt]:.1f}x, "
              f"Radau {out['speedup_vs_radau_by_option'][opt]:.1f}x")
        pr = out["profile_by_option"][opt]
        print(f"profile of {opt} on route 1 ({pr['wall_s'] * 1e3:.0f} ms; {pr['accepted_steps']} steps, "
              f"{pr['rejected_steps']} rejected, {pr['jacobians']} Jacobians, {pr['rhs_calls']} RHS calls):")
        for k, x in pr["parts_s"].items():
            print(f"  {k:55s} {x * 1e3:7.1f} ms  {pr['parts_pct'][k]:5.1f} %")
    _print_methods(out["methods"])


def _args(argv):
    ap = argparse.ArgumentParser(prog="tcsim bench", description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=5, help="timed runs per route (>= 5)")
    ap.add_argument("--out", default=str(ROOT / "results" / "bench" / "bench.json"))
    ap.add_argument("--scipy-length", type=float, default=60.0,
                    help="metres of route (from the start) integrated by LSODA and by ROS2 for the ratio")
    ap.add_argument("--methods", default="ros34pw2",
                    help="comma-separated solver options (tcsim/params/solver/<option>.yaml) benchmarked beside the default "
                         "in (f); empty: none")
    ap.add_argument("--batch", type=int, default=0, help="(g) alone: a map-like batch of this many simulations")
    ap.add_argument("--set", action="append", default=[], help="a conf override for --batch (solver=ros34pw2)")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    args = _args(argv)
    from pipeline.engine.config import load_system, paper_route
    if args.batch > 0:
        b = batch_throughput(load_system, args.batch, args.set)
        print(f"map-like batch: {b['simulations']} simulations, {b['cpu_s']:.2f} s CPU, {b['wall_s']:.2f} s wall: "
              f"{b['sims_per_cpu_s']:.2f} simulations per CPU second")
        return 0
    system = load_system()
    sol = system.solver
    readings = ("QF1", "QF1a", "QF1d")
    out = {"sim_median_s": {}, "qf1": {}, "qf1_ref": {}, "qf1_rel_err": {}, "settings": dc.asdict(sol),
           "qf_rel_err": {q: {} for q in readings}}
    rows = []
    rows_sp = []
    for num in (1, 5):
        route, v = paper_route(num)
        med, res = _time_sim(route, system, v, max(5, args.runs))
        ref_sys = system.with_solver(step=sol.step / 4, atol_q=sol.atol_q / 100, atol_u=sol.atol_u / 100,
                                     rtol=sol.rtol / 100)
        ref = simulate(route, ref_sys, v=v, outputs="qf")
        err = abs(res.qf["QF1"] - ref.qf["QF1"]) / abs(ref.qf["QF1"])
        key = f"route{num}"
        out["sim_median_s"][key] = med
        out["qf1"][key] = res.qf["QF1"]
        out["qf1_ref"][key] = ref.qf["QF1"]
        out["qf1_rel_err"][key] = err
        for q in readings:      # every reading's error (the project's default is model.qf, QF1d)
            out["qf_rel_err"][q][key] = abs(res.qf[q] - ref.qf[q]) / abs(ref.qf[q])
        rows.append((key, med, res.qf["QF1"], ref.qf["QF1"], err, res.status))
    # (a'') the bogie car on the same cases
    out["bogie"] = _bench_bogie(load_system, paper_route, out["sim_median_s"], readings, max(5, args.runs))
    # (b') the same error for the kinked 3rd-degree parabola (its slope jumps make it the hardest case;
    # informative, not one of the issue's keys): routes 1, 3, 5
    from tcsim.curves import Parabola3
    out["qf1_rel_err_parabola"] = {}
    for num in (1, 3, 5):
        route, v = paper_route(num, shape=Parabola3())
        res = simulate(route, system, v=v, outputs="qf")
        ref = simulate(route, ref_sys, v=v, outputs="qf")
        ok = res.status == "ok" and ref.status == "ok"
        out["qf1_rel_err_parabola"][f"route{num}"] = (abs(res.qf["QF1"] - ref.qf["QF1"]) / abs(ref.qf["QF1"])
                                                      if ok else float("nan"))
        for q in readings:
            out["qf_rel_err"][q][f"parabola_route{num}"] = (abs(res.qf[q] - ref.qf[q]) / abs(ref.qf[q])
                                                            if ok else float("nan"))
    # (c) scipy's LSODA, Radau and BDF on the first part of route 1 (from the default start into the TC),
    # same RHS and tolerances; ROS2 on the same stretch
    from tcsim.simulate import start_of
    route, v = paper_route(1)
    s_from = start_of(route, system)
    s_to = route.tc_start + args.scipy_length
    win = (route.tc_start, s_to)
    simulate(route, system, v=v, outputs="qf", s_end=s_to, qf_window=win)
    walls = []
    for _ in range(5):
        t0 = time.perf_counter()
        r_own = simulate(route, system, v=v, outputs="qf", s_end=s_to, qf_window=win)
        walls.append(time.perf_counter() - t0)
    wall_own = float(np.median(walls))
    out["ros2_qf1_partial"] = r_own.qf["QF1"]
    out["ros2_same_stretch_s"] = wall_own
    out["scipy_stretch_m"] = [s_from, s_to]
    options = [o for o in args.methods.split(",") if o and o != "default"]
    own = {"default": wall_own} | {opt: _stretch_time(route, load_system([f"solver={opt}"]), v, s_to, win)
                                   for opt in options}   # each integrator option of (f) on the same stretch
    out["same_stretch_s"] = own
    for method in ("LSODA", "Radau", "BDF"):     # the median wall time of 3 solves (the same steps each time)
        runs = [scipy_run(route, system, v, s_from, s_to, method) for _ in range(3)]
        wall_sp = float(np.median([r[0] for r in runs]))
        _, q_sp, st_sp, n_sp = runs[-1]
        key = method.lower()
        out[f"scipy_{key}_s"] = wall_sp
        out[f"scipy_{key}_qf1_partial"] = q_sp
        out[f"speedup_vs_{key}"] = wall_sp / wall_own
        for opt in options:
            out.setdefault(f"speedup_vs_{key}_by_option", {})[opt] = wall_sp / own[opt]
        rows_sp.append((method, wall_sp, n_sp, st_sp, q_sp))
    out |= _per_call(system, route, v)          # (d) per-call times
    # (e) profile of one simulation (route 1): which part costs what
    out["profile"] = _profile(route, system, v)
    out["profile_by_option"] = {opt: _profile(route, load_system([f"solver={opt}"]), v) for opt in options}
    # (f) the integrator options beside the default
    out["methods"] = bench_methods(load_system, paper_route, ["default"] + options, max(5, args.runs))
    _print(out, rows, rows_sp, wall_own, r_own, s_from, s_to, sol)
    _print_options(out, options, own)
    path = Path(args.out)
    from pipeline.engine.store import atomic_write_text      # temporary name, renamed; the umask's permissions

    atomic_write_text(path, json.dumps(out, indent=2, default=float))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
