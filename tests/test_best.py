"""Tests of experiment `best` (conf/experiment/best.yaml): nested warm starts, staged batches, the
best-known optimum per cell, failure propagation from a source to its dependants, and the dask
executor. The batches run on model=surrogate (pipeline/surrogate.py, a fast stand-in); one test
checks the stored vehicle-model results of results/best when they exist.

What can be wrong, and the check that would catch it:
- a warm start not started from its source's optimum: its f_initial is the QF of the best stored
  source optimum of the same deterministic model, to rounding (an independent re-read of the store);
- the nesting QF(IDZ 1) <= QF(IDZ 2) <= QF(IDZ 3): the feasible set of IDZ k lies inside that of
  IDZ k - 1 (PAPER-NOTES §3) and the tighter optimum is a start, so a violation is a bug;
- a dependant's hash not following its source's: the re-run rule would keep a stale warm start.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.all import run_batch
from tcsim.curves import demand
from pipeline.jobs import batch_root, experiment_jobs, job_stage, nested_plan
from pipeline.report import best_frame
from pipeline.schema import InitialCfg
from pipeline.store import Store, read_table

REPO = Path(__file__).resolve().parents[1]
BEST = ["experiment=best", "model=surrogate", "runtime.progress=false", "runtime.executor=serial",
        "optimiser.i_lim=40", "optimiser.restart_budget=16", "job.rounds=1"]
#: columns that hold timings (differ between two runs of the same jobs)
TIMING = ("wall_s", "elapsed_s", "runs")
REL = 1e-12  # rounding of the normalisation A -> A' of a start (relative)


def _run(tmp: Path, *extra) -> tuple[int, Path]:
    ov = BEST + [f"runtime.results_dir={tmp}", *extra]
    rc = run_batch(ov)
    root, _ = batch_root(ov)
    return rc, root


@pytest.fixture(scope="module")
def route3(tmp_path_factory):
    """experiment best on route 3 (degree 8: IDZ 3, 2, 1) with the surrogate, serial."""
    rc, root = _run(tmp_path_factory.mktemp("best"), "experiment.routes=[route3]")
    assert rc == 0
    return root


def test_nested_plan_and_initial_kind_optimum():
    assert nested_plan([1, 2, 3]) == [(2, 3), (1, 2)]
    assert nested_plan([1, 2]) == [(1, 2)]          # degree 6: no IDZ 3
    assert nested_plan([2, 1, 3]) == [(2, 3), (1, 2)]
    assert nested_plan([1]) == []
    with pytest.raises(ValueError, match="initial.sources"):
        InitialCfg(kind="optimum", variant="from-idz3")
    with pytest.raises(ValueError, match="one config hash per source"):
        InitialCfg(kind="optimum", variant="from-idz3", sources=("a", "b"), source_hashes=("h",))
    with pytest.raises(ValueError, match="from-<name>"):
        InitialCfg(kind="optimum", variant="idz3", sources=("a",), source_hashes=("h",))


def test_staged_nested_run_writes_every_cell(route3):
    opt = read_table(route3, "optimum")
    got = sorted(zip(opt["idz"], opt["initial"]))
    assert got == [(1, "from-idz2"), (1, "y1"), (1, "y2"), (2, "from-idz3"), (2, "y1"), (2, "y2"), (3, "y1"),
                   (3, "y2")]
    recs = {r["job_id"]: r for r in Store(route3).records()}
    assert len(recs) == 10 and all(r["status"] == "done" for r in recs.values())   # 8 optimisations, 2 baselines
    sims = read_table(route3, "simulations")
    assert len(sims[sims["curve"] == "optimum"]) == 8
    # point 3: every job records its own stopping test (name, tolerance, value) and the restart check's gain
    for c in ("convergence_test", "convergence_tol", "convergence_holds", "convergence_restart_improvement",
              "convergence_restart_rtol", "converged", "n_evaluations"):
        assert opt[c].notna().all(), c
    held = opt[opt["convergence_holds"]]     # COBYQA exposes its final radius only when the test holds
    assert len(held) and (held["convergence_value"] <= held["convergence_tol"]).all()
    assert (opt["converged"] == (opt["convergence_holds"] & (opt["convergence_restart_improvement"]
                                                              < opt["convergence_restart_rtol"]))).all()
    # stages: a dependant started after its sources had finished (their records' start times)
    for dep, src in (("optimise-route3-idz2-from-idz3", "optimise-route3-idz3-y"),
                     ("optimise-route3-idz1-from-idz2", "optimise-route3-idz2-")):
        ends = [r["started"] + r["wall_s"] for k, r in recs.items() if k.startswith(src)]
        assert recs[dep]["started"] >= max(ends)


def test_warm_start_is_the_best_source_optimum(route3):
    opt = read_table(route3, "optimum").set_index("job_id")
    for dep, k in (("optimise-route3-idz2-from-idz3", 3), ("optimise-route3-idz1-from-idz2", 2)):
        src = opt[(opt["idz"] == k)]
        assert len(src) == (2 if k == 3 else 3)                 # every start of the tighter cell is a source
        winner = src["f_best"].idxmin()
        assert opt.loc[dep, "start_job"] == winner
        assert opt.loc[dep, "start_f"] == pytest.approx(src["f_best"].min(), rel=REL)
        # the model is deterministic: the warm start's first simulation is the source optimum's QF
        assert opt.loc[dep, "f_initial"] == pytest.approx(src["f_best"].min(), rel=1e-9)
        assert opt.loc[dep, "f_best"] <= opt.loc[dep, "f_initial"]


def _check_nesting(t: pd.DataFrame) -> None:
    for route, g in t.groupby("route"):
        q = g.set_index("idz")["qf"]
        for a, b in zip(sorted(q.index), sorted(q.index)[1:]):
            assert q[a] <= q[b] * (1 + REL), f"{route}: QF(IDZ {a}) = {q[a]} > QF(IDZ {b}) = {q[b]}"
    assert t["nested"].all()


def test_nesting_holds_on_the_stored_results(route3):
    t = best_frame(route3)
    own = t[t["route"] == "route3"]
    assert list(own["idz"]) == [1, 2, 3] and (own["starts"] == [3, 3, 2]).all()
    _check_nesting(t)
    opt = read_table(route3, "optimum")
    for _, r in own.iterrows():   # best over its starts
        assert r["qf"] == opt[opt["idz"] == r["idz"]]["f_best"].min()
    # route 4 is route 3's problem with the initial curve y2: the same cells, % against y2's QF
    twin = t[t["route"] == "route4"]
    assert (twin["computed_on"] == "route3").all() and list(twin["qf"]) == list(own["qf"])
    q = opt.set_index("initial")["f_initial"]
    ratio = own["pct_initial"].to_numpy() / twin["pct_initial"].to_numpy()
    assert ratio == pytest.approx(q["y2"].iloc[0] / q["y1"].iloc[0], rel=1e-12)
    assert len(t[t["route"].isin(["route1", "route2", "route5", "route6"])]) == 0   # other problems


def test_stored_best_results_nest():
    """The stored vehicle-model results of `make all` (results/best): 16 cells, nesting on every route."""
    root = REPO / "results" / "best"
    man = root / "experiment.json"
    if not man.exists():
        pytest.skip("results/best not computed (make all)")
    store = Store(root)
    if not all(store.is_done(j["id"], j["config_hash"]) for j in json.loads(man.read_text())["jobs"]):
        pytest.skip("results/best is not complete (make all)")
    paper = REPO / "results" / "paper"
    t = best_frame(root, paper if (paper / "optimum").exists() else None)
    assert len(t) == 16 and sorted(t["route"].unique()) == [f"route{i}" for i in range(1, 7)]
    _check_nesting(t)
    assert t["converged"].all(), t.loc[~t["converged"], ["route", "idz"]].to_string()
    if "best_le_paper" in t:    # the paper method's optimum of every cell is one of best's starts
        ok = t["best_le_paper"] | (t["paper_residual"] >= 1e-9)   # (made feasible where it is off the demand)
        assert ok.all(), t[["route", "idz", "qf", "paper_qf", "paper_residual"]].to_string()


def test_polish_from_paper_starts_every_cell_from_the_paper_optimum(tmp_path):
    """experiment.polish_from: after the paper batch, each cell of best also starts from the paper
    method's stored optimum of the same problem (route 1 and route 2 are one problem), and its
    best-known optimum is then no worse than the paper method's."""
    common = [o for o in BEST if not o.startswith("experiment")] + [f"runtime.results_dir={tmp_path}"]
    assert run_batch(["experiment=paper", "experiment.routes=[route1,route2]", *common], report=False) == 0
    paper_root, _ = batch_root(["experiment=paper", *common])
    rc, root = _run(tmp_path, "experiment.routes=[route1]")
    assert rc == 0
    by = {j.id: j for j in experiment_jobs(BEST + [f"runtime.results_dir={tmp_path}", "experiment.routes=[route1]"])[1]}
    opt = read_table(root, "optimum").set_index("initial", append=False)
    popt = read_table(paper_root, "optimum")
    it = read_table(root, "iterations")
    for idz in (1, 2):
        cell = opt[opt["idz"] == idz]
        dem = demand(6, idz)
        for src_route, start in (("route1", "y1"), ("route2", "y2")):   # routes 1 and 2: one problem
            job = by[f"optimise-route1-idz{idz}-from-paper-{src_route}"]
            init = job.cfg["initial"]
            assert init["sources"] == [f"optimise-{src_route}-idz{idz}-{start}"]
            assert init["source_results"] == [paper_root.name]
            assert job_stage(job, by) == 1                  # its source is another batch's, done
            p0 = popt[(popt["route"] == src_route) & (popt["idz"] == idz)].iloc[0]
            row = cell.loc[f"from-paper-{src_route}"]
            assert row["start_job"] == f"{paper_root.name}/optimise-{src_route}-idz{idz}-{start}"
            assert float(row["start_f"]) == pytest.approx(float(p0["f_best"]), rel=REL)
            x0 = it[(it["idz"] == idz) & (it["initial"] == f"from-paper-{src_route}") & (it["index"] == 0)].iloc[0]
            A0 = np.array([x0[f"A{p}"] for p in dem.powers])
            assert np.max(np.abs(dem.residuals(A0))) < 1e-9       # the start meets the demand exactly
            A_paper = np.array([p0[f"A{p}"] for p in dem.powers])
            if np.max(np.abs(dem.residuals(A_paper))) < 1e-9:     # a feasible paper optimum: the start itself
                assert float(row["f_initial"]) == pytest.approx(float(p0["f_best"]), rel=REL)
            assert float(row["f_best"]) <= float(row["f_initial"])
    # the nested IDZ 1 start takes the IDZ 2 from-paper job as one of its sources
    assert "optimise-route1-idz2-from-paper-route2" in by["optimise-route1-idz1-from-idz2"].cfg["initial"]["sources"]
    t = best_frame(root, paper_root)
    assert len(t) == 4                                  # routes 1 and 2 (computed on route 1), IDZ 1 and 2
    feasible = t["paper_residual"] < 1e-9               # the penalty method may end off the constraints
    assert t.loc[feasible, "best_le_paper"].all()
    _check_nesting(t)


def test_polish_from_without_paper_results_adds_no_start(tmp_path, capsys):
    _, jobs = experiment_jobs(BEST + [f"runtime.results_dir={tmp_path}", "experiment.routes=[route1]"])
    assert not [j.id for j in jobs if "from-paper" in j.id]
    assert "no from-paper start" in capsys.readouterr().err


def test_dependant_of_a_failed_source_is_failed_with_the_reason(tmp_path):
    bad = "optimise-route1-idz2-y1"
    rc, root = _run(tmp_path, "experiment.routes=[route1]", f"experiment.job_overrides={{{bad}:['model.fail=raise']}}")
    assert rc == 1
    recs = {r["job_id"]: r for r in Store(root).records()}
    assert recs[bad]["status"] == "failed" and "model.fail=raise" in recs[bad]["error"]
    dep = recs["optimise-route1-idz1-from-idz2"]
    assert dep["status"] == "failed"
    assert dep["error"].startswith(f"SourceError: source job {bad} is failed: RuntimeError: model.fail=raise")
    others = ["optimise-route1-idz2-y2", "optimise-route1-idz1-y1", "optimise-route1-idz1-y2",
              "simulate-route1-parabola3", "simulate-route1-initial-y1"]
    assert all(recs[j]["status"] == "done" for j in others)   # the others went on


def test_dependant_hash_follows_its_source():
    base = ["experiment=best", "model=surrogate", "experiment.routes=[route3]"]
    _, a = experiment_jobs(base)
    _, b = experiment_jobs(base + ["experiment.job_overrides={optimise-route3-idz3-y1:['optimiser.initial_step=0.05']}"])
    ha, hb = {j.id: j.hash for j in a}, {j.id: j.hash for j in b}
    changed = sorted(k for k in ha if ha[k] != hb[k])
    # the source, its dependant (IDZ 2 from IDZ 3) and, through it, the IDZ 1 warm start (a source of its own)
    assert changed == ["optimise-route3-idz1-from-idz2", "optimise-route3-idz2-from-idz3", "optimise-route3-idz3-y1"]
    by = {j.id: j for j in a}
    dep = by["optimise-route3-idz1-from-idz2"]
    assert dep.cfg["initial"]["sources"] == ["optimise-route3-idz2-y1", "optimise-route3-idz2-y2",
                                             "optimise-route3-idz2-from-idz3"]
    assert dep.cfg["initial"]["source_hashes"] == [by[s].hash for s in dep.cfg["initial"]["sources"]]
    assert {j.id: job_stage(j, by) for j in a if job_stage(j, by)} == {"optimise-route3-idz2-from-idz3": 1,
                                                                     "optimise-route3-idz1-from-idz2": 2}


def _table(root: Path, table: str) -> pd.DataFrame:
    df = read_table(root, table)
    df = df.drop(columns=[c for c in TIMING if c in df.columns])
    return df.sort_values([c for c in ("route", "idz", "initial", "curve", "index") if c in df.columns]) \
        .reset_index(drop=True)


def test_dask_local_cluster_gives_the_joblib_results(tmp_path):
    pytest.importorskip("dask.distributed")
    common = ["experiment.routes=[route1]", "runtime.n_jobs=2"]
    rc1, jl = _run(tmp_path / "joblib", *common, "runtime.executor=joblib")
    rc2, dk = _run(tmp_path / "dask", *common, "runtime.executor=dask")
    assert rc1 == rc2 == 0 and jl.name == dk.name      # the executor is not content: the same folder name
    for table in ("optimum", "iterations", "simulations"):
        pd.testing.assert_frame_equal(_table(jl, table), _table(dk, table), check_exact=True)
    recs = json.loads((dk / "experiment.json").read_text())
    assert len(recs["jobs"]) == 7
    assert math.isfinite(read_table(dk, "optimum")["f_best"].max())
