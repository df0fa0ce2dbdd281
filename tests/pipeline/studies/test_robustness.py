"""pipeline.studies.robustness (rankings under model variants) and pipeline.studies.calibrate (its design and choice).

Run on the surrogate model (pipeline/engine/surrogate.py, a fast stand-in, never a
result): its parameters model.f_body / model.zeta play the model variants,
and the values are checked against the surrogate simulated directly.
"""
from __future__ import annotations

import json
import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from pipeline.report.html import render
from omegaconf import OmegaConf

from pipeline.studies import calibrate as C
from pipeline.studies import robustness as R
from pipeline.engine.config import compose, plausible_ranges, route_spec
from pipeline.engine.surrogate import simulate_surrogate
from tcsim.curves import PolyCurve, Sine, VienneseBend, standard_curve

SURR = ["model=surrogate", "route=route3", "job.task=simulate"]
#: f_body [Hz], zeta [-] of conf/model/surrogate.yaml (baseline) and of the variant that reorders sine / Viennese
BASE_FZ, FLIP_FZ = (0.7, 0.25), (1.0, 0.1)
VARIANTS = {"baseline": [], "flip": ["model.f_body=1.0", "model.zeta=0.1"], "same": ["model.f_body=0.7"]}


def _routes():
    cfg = OmegaConf.to_container(compose(SURR), resolve=True)
    spec = route_spec(3)
    curves = [("initial", "initial y1 (n=8)", standard_curve(spec.degree, spec.initial)),
              ("sine", "sine", Sine()), ("viennese", "Viennese bend", VienneseBend())]
    return [{"route": "route3", "number": 3, "config": cfg, "curves": curves}], spec


def _by_hand(spec, shapes, f_body, zeta):
    return {k: simulate_surrogate(spec.route(s), v=spec.v, f_body=f_body, zeta=zeta, dt=0.005).qf["QF1"]
            for k, _, s in shapes}


@pytest.fixture(scope="module")
def table():
    routes, spec = _routes()
    return R.robustness_table(routes, VARIANTS, n_jobs=1), routes, spec


def test_every_curve_and_variant_is_a_row_with_its_hand_computed_qf_and_rank(table):
    df, routes, spec = table
    assert list(df.columns) == list(R.COLUMNS) and len(df) == 3 * 3
    assert set(zip(df["curve"], df["variant"])) == {(c, v) for c in ("initial", "sine", "viennese") for v in VARIANTS}
    for variant, (f, z) in (("baseline", BASE_FZ), ("flip", FLIP_FZ), ("same", BASE_FZ)):
        hand = _by_hand(spec, routes[0]["curves"], f, z)
        g = df[df["variant"] == variant].set_index("curve")
        for k, q in hand.items():
            assert g.loc[k, "qf"] == pytest.approx(q, rel=1e-12)
        order = sorted(hand, key=hand.get)                        # rank 1 = lowest QF1, by hand
        assert [int(g.loc[k, "rank"]) for k in order] == [1, 2, 3]
    ref = df[(df["variant"] == "baseline") & (df["curve"] == "initial")]["qf"].iloc[0]
    np.testing.assert_allclose(df["qf_over_baseline_initial"], df["qf"] / ref, rtol=1e-12)
    assert (df["status"] == "ok").all() and set(df["reading"]) == {"QF1"}


def test_same_winner_flag_is_false_when_a_variant_reorders_the_winner(table):
    df, routes, spec = table
    base = _by_hand(spec, routes[0]["curves"], *BASE_FZ)
    flip = _by_hand(spec, routes[0]["curves"], *FLIP_FZ)
    assert min(base, key=base.get) == "sine" and min(flip, key=flip.get) == "viennese"   # the constructed case
    w = R.winners(df).iloc[0]
    assert w["winner_baseline"] == "sine" and w["winner_flip"] == "viennese" and not w["same_winner"]
    gaps = [100 * (sorted(d.values())[1] - min(d.values())) / min(d.values()) for d in (base, flip)]
    assert w["margin_pct"] == pytest.approx(min(gaps), rel=1e-9)
    # without the reordering variant the flag holds
    keep = R.winners(df[df["variant"] != "flip"]).iloc[0]
    assert keep["same_winner"] and keep["winner_same"] == "sine"
    assert "the winner CHANGES" in R.markdown(df) and "1 of 1" not in R.markdown(df)
    sec = render(R.robustness_section(df))
    assert '<tr class="warn"><td>3</td><td>NO</td>' in sec and sec.count("<tr") == 1 + 1 + 1 + len(df)


def test_a_variant_equal_to_the_baseline_is_simulated_once():
    routes, _ = _routes()
    groups = R.unique_variants(routes, VARIANTS)
    assert groups == {"baseline": ["baseline", "same"], "flip": ["flip"]}


def test_workers_only_where_each_gets_enough_simulations(table, monkeypatch):
    """A worker process costs its start (imports, numba's cache load): the variants run in this process
    unless each worker gets SIMS_PER_WORKER simulations; never more workers than cores or tasks.
    The table is the same through a worker pool."""
    per = R.SIMS_PER_WORKER
    monkeypatch.setattr(R.os, "cpu_count", lambda: 4)
    assert R.workers(-1, 8, 40) == 1 and R.workers(2, 8, 2 * per - 1) == 1
    assert R.workers(2, 8, 2 * per) == 2 and R.workers(-1, 8, 100 * per) == 4 and R.workers(-1, 3, 100 * per) == 3
    assert R.workers(1, 8, 100 * per) == 1 and R.workers(6, 8, 5 * per) == 5
    monkeypatch.setattr(R, "SIMS_PER_WORKER", 1)
    routes, _ = _routes()
    pd.testing.assert_frame_equal(R.robustness_table(routes, VARIANTS, n_jobs=2), table[0])


def test_a_failed_simulation_is_a_row_and_breaks_the_flag():
    routes, _ = _routes()
    df = R.robustness_table(routes, {"baseline": [], "broken": ["model.fail=raise"]}, n_jobs=1)
    bad = df[df["variant"] == "broken"]
    assert len(bad) == 3 and (bad["status"] == "error").all() and bad["rank"].isna().all()
    assert bad["reason"].str.contains("model.fail=raise").all() and bad["qf"].isna().all()
    w = R.winners(df).iloc[0]
    assert not w["same_winner"] and w["n_failed"] == 3 and w["winner_broken"] == ""


def test_apply_overrides_sets_leaves_and_replaces_groups():
    cfg = OmegaConf.to_container(compose(["route=route3", "job.task=simulate"]), resolve=True)
    out = R.apply_overrides(cfg, ["vehicle.suspension.c_y=3.0e4", "solver.tread_contact=single"])
    assert out["vehicle"]["suspension"]["c_y"] == 30000.0 and out["solver"]["tread_contact"] == "single"
    assert cfg["vehicle"]["suspension"]["c_y"] == 45000.0          # the stored config is not changed
    lit = OmegaConf.to_container(compose(["vehicle=hsfv1_literal"]), resolve=True)["vehicle"]
    assert R.apply_overrides(cfg, ["vehicle=hsfv1_literal"])["vehicle"] == lit


def _folder(tmp_path):
    """A one-route experiment folder: the surrogate route 3 job and one stored optimum (the paper's
    printed route 3 IDZ = 2 optimum as its A')."""
    from pipeline.engine.store import Store
    from tcsim.paper import table4

    root = tmp_path / "exp"
    cfg = OmegaConf.to_container(compose(SURR + ["job.curve=parabola3"]), resolve=True)
    root.mkdir()
    (root / "experiment.json").write_text(json.dumps({"experiment": "paper", "variant": {},
                                                      "jobs": [{"id": "simulate-route3-parabola3", "config": cfg}]}))
    cell = next(c for c in table4() if c.route == 3 and c.idz == 2)
    Store(root).write_table("optimum", {"route": "route3", "idz": 2, "initial": "y1"},
                            pd.DataFrame([{f"A{p}": a for p, a in cell.coefficients.items()}]), {"config": cfg})
    return root, cell


def test_cli_on_an_experiment_folder(tmp_path):
    root, cell = _folder(tmp_path)
    var = tmp_path / "v.yaml"
    var.write_text("variants:\n  baseline: []\n  flip: [model.f_body=1.0, model.zeta=0.1]\n")
    assert R.main([str(root), "--variants", str(var), "--n-jobs", "2", "--quiet"]) == 0
    df = pd.read_parquet(root / "report" / "robustness.parquet")
    assert len(df) == 3 * 2 and set(df["curve"]) == {"initial", "parabola3", "optimum-idz2-y1"}
    spec = route_spec(3)
    opt = simulate_surrogate(spec.route(PolyCurve(cell.coefficients)), v=spec.v, f_body=1.0, zeta=0.1, dt=0.005)
    got = df[(df["variant"] == "flip") & (df["curve"] == "optimum-idz2-y1")]["qf"].iloc[0]
    assert got == pytest.approx(opt.qf["QF1"], rel=1e-12)
    for f in ("robustness.csv", "robustness.md", "robustness.png"):
        assert (root / "report" / f).stat().st_size > 0


@pytest.mark.parametrize("line, words", [
    ("bad: [vehicle.suspension.nonexistent=3]", ["'bad'", "vehicle.suspension.nonexistent"]),
    ("typo: [vehicle.suspension.c_y=soft]", ["'typo'", "c_y", "expected a number"]),
    ("moved: [route=route4]", ["'moved'", "route=route4", "may not change"]),
    ("reread: [model.qf=QF1]", ["'reread'", "model.qf"]),
    ("notalist: vehicle.suspension.c_y=3e4", ["'notalist'", "list"]),
])
def test_a_bad_variant_exits_2_naming_it(tmp_path, capsys, line, words):
    root, _ = _folder(tmp_path)
    var = tmp_path / "v.yaml"
    var.write_text(f"variants:\n  baseline: []\n  {line}\n")
    assert R.main([str(root), "--variants", str(var), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert all(w in err for w in words), err
    assert not (root / "report" / "robustness.parquet").exists()


def test_the_default_variants_compose_and_name_the_brief_set():
    v = R.load_variants()
    R.check_variants(v)
    assert list(v)[0] == "baseline" and v["baseline"] == []
    flat = {o for ovr in v.values() for o in ovr}
    for o in ("vehicle.suspension.c_y=3.0e4", "vehicle.suspension.c_y=6.0e4", "vehicle.wheelset.spin=nominal",
              "vehicle.wheelset.spin=free_rolling", "vehicle.wheelset.spin=dof", "solver.tread_contact=single",
              "solver.contact_smoothing=1.0e-4", "solver.kinks=impulse", "solver.kinks=pointwise"):
        assert o in flat
    with pytest.raises(R.VariantError, match="unknown variant"):
        R.load_variants(only=["nope"])


# ----------------------------------------------------------------- calibration
def test_calibration_design_stays_inside_the_ranges_and_is_a_latin_hypercube():
    space = C.parameter_space()
    rng = plausible_ranges()
    assert list(space["name"]) == list(C.PARAMETERS)
    for _, p in space.iterrows():
        assert (p["low"], p["high"]) == rng[p["key"]] and p["low"] <= p["default"] <= p["high"]
    n = 30
    pts = C.sample_points(space, n_lhs=n, seed=11)
    assert len(pts) == 1 + 3 * len(space) + n
    for _, p in space.iterrows():
        x = pts[p["name"]]
        assert ((x >= p["low"]) & (x <= p["high"])).all()
        lhs = pts.loc[pts["kind"] == "lhs", p["name"]].to_numpy()
        strata = np.floor((lhs - p["low"]) / (p["high"] - p["low"]) * n).astype(int)
        assert sorted(strata) == list(range(n))                  # one point in each of the n strata
        oat = pts[pts["parameter"] == p["name"]].set_index("kind")[p["name"]]
        assert (oat["oat-low"], oat["oat-mid"], oat["oat-high"]) == (p["low"], 0.5 * (p["low"] + p["high"]), p["high"])
    for _, r in pts[pts["kind"].str.startswith("oat")].iterrows():   # the others stay at their defaults
        others = [n_ for n_ in space["name"] if n_ != r["parameter"]]
        assert all(r[o] == d for o, d in zip(others, space.set_index("name").loc[others, "default"]))


def test_calibration_metrics_are_validates_for_the_default_point():
    """evaluate() of the default point = pipeline.studies.paper_optima's summary row of the configuration's reading."""
    from pipeline.studies.paper_optima import paper_optima, summarise

    got = C.evaluate({}, ["model=surrogate"])
    df, facts = paper_optima(["model=surrogate"])
    ref = summarise(df).set_index("reading").loc[facts["default"]]
    assert got["status"] == "ok" and got["runs"] == 6 * 2 + 12
    for m in ("n_ok", "n_beats_initial", "n_beats_parabola"):
        assert got[m] == ref[m], m
    for m in ("spearman_rho", "mean_abs_diff_pp", "mean_abs_diff_parabola_pp"):
        assert got[m] == pytest.approx(ref[m], rel=1e-12), m


def test_calibration_markdown_cells():
    """calibration.md's one-at-a-time table: counts without decimals, rho with 2, the difference with 1, a
    failed point's cells empty (NaN), and too few Latin-hypercube points said in words."""
    space = C.parameter_space(["c_y"])
    base = {"status": "ok", "n_ok": 12, "reading": "QF1d/pointwise", "runs": 36, "c_y": 45000.0}
    t = pd.DataFrame([
        {**base, "point": 0, "kind": "default", "parameter": "", "n_beats_initial": 9, "spearman_rho": 0.614,
         "mean_abs_diff_pp": 4.26, "n_beats_parabola": 3},
        {**base, "point": 1, "kind": "oat-low", "parameter": "c_y", "n_beats_initial": 11, "spearman_rho": -0.176,
         "mean_abs_diff_pp": 8.46, "n_beats_parabola": 1, "c_y": 30000.0},
        {**base, "point": 2, "kind": "oat-mid", "parameter": "c_y", "n_beats_initial": 10,
         "spearman_rho": float("nan"), "mean_abs_diff_pp": 2.04, "n_beats_parabola": 0},
        {"point": 3, "kind": "oat-high", "parameter": "c_y", "status": "error", "reason": "config", "runs": 0,
         "c_y": 60000.0},
    ])
    md = C.markdown(t, space, "kept")
    p = space.iloc[0]
    assert (f"| c_y (vehicle.suspension.c_y) | {p['low']:g}-{p['high']:g} (default {p['default']:g}) | "
            "11 / 10 /  | -0.18 /  /  | 8.5 / 2.0 /  | 1 / 0 /  |") in md
    assert "| default | | 9 | 0.61 | 4.3 | 3 |" in md
    assert "Latin hypercube: 0 completed point(s), too few for correlations." in md


def test_choose_applies_the_stated_criterion():
    base = {"status": "ok", "n_ok": 12, "reading": "QF1d/pointwise", "parameter": ""}
    t = pd.DataFrame([
        {**base, "point": 0, "kind": "default", "n_beats_initial": 12, "spearman_rho": 0.80, "mean_abs_diff_pp": 20.0},
        {**base, "point": 1, "kind": "lhs", "n_beats_initial": 12, "spearman_rho": 0.79, "mean_abs_diff_pp": 5.0},
        {**base, "point": 2, "kind": "lhs", "n_beats_initial": 11, "spearman_rho": 0.90, "mean_abs_diff_pp": 6.0},
        {**base, "point": 3, "kind": "lhs", "n_beats_initial": 12, "spearman_rho": 0.85, "mean_abs_diff_pp": 16.5},
        {**base, "point": 4, "kind": "lhs", "n_beats_initial": 12, "spearman_rho": 0.80, "mean_abs_diff_pp": 15.9},
    ])
    best, text = C.choose(t)          # needs mean diff <= 20 - max(3, 0.2 * 20) = 16 with rho, count not lower
    assert int(best["point"]) == 4 and "16.00" in text
    best, text = C.choose(t[t["point"] != 4])
    assert best is None and text.startswith("No point")
    assert C.round_sig(49772.3) == 49800.0 and C.round_sig(0.55148) == 0.551


def test_the_calibrated_vehicle_changes_only_the_calibrated_keys():
    """tcsim/params/vehicle/hsfv1_calibrated.yaml inherits hsfv1 and differs in the calibrated keys (and its name),
    each inside its plausible range; hsfv1 stays the default."""
    from tcsim.parameters import PARAMS_DIR

    text = (PARAMS_DIR / "vehicle" / "hsfv1_calibrated.yaml").read_text()
    assert "CALIBRATED to the paper's Table 4 optima" in text
    cal = OmegaConf.to_container(compose(["vehicle=hsfv1_calibrated"]).vehicle, resolve=True)
    ref = OmegaConf.to_container(compose([]).vehicle, resolve=True)
    assert ref["name"] == "hsfv1" and cal["name"] == "hsfv1_calibrated"

    def flat(d, pre=""):
        return {k2: v2 for k, v in d.items() for k2, v2 in (flat(v, f"{pre}{k}.").items() if isinstance(v, dict)
                                                            else [(f"{pre}{k}", v)])}
    fc, fr = flat(cal), flat(ref)
    changed = {k for k in fr if fc[k] != fr[k]} - {"name"}
    assert set(fc) == set(fr) and changed <= {k.split(".", 1)[1] for k in C.PARAMETERS.values()} and changed
    rng = plausible_ranges()
    for k in changed:
        lo, hi = rng[f"vehicle.{k}"]
        assert lo <= fc[k] <= hi and not math.isnan(fc[k])


def test_the_bogie_car_variant_runs_at_its_own_solver_tolerances():
    """The bogie_car variant is the vehicle alone; applied to a stored job config it brings the solver set the vehicle
    selects (tcsim/params/solver/ros34pw2_stiff.yaml) and keeps the run's kink reading and any tolerance the job set
    itself."""
    from pipeline.engine.config import build, compose
    from pipeline.studies.robustness import apply_overrides, load_variants
    from tcsim.parameters import parameter_set
    from tcsim.system import SolverParams

    ovr = load_variants(only=["bogie_car"])["bogie_car"]
    assert ovr == ["vehicle=cooperrider"]
    own_set, default = parameter_set("solver", "ros34pw2_stiff"), parameter_set("solver", "default")
    stored = OmegaConf.to_container(compose(["job.task=simulate", "solver.kinks=pointwise"]), resolve=True)
    eff = apply_overrides(stored, ovr)
    assert eff["vehicle"]["name"] == "cooperrider"
    assert build(eff["solver"], SolverParams) == dataclasses.replace(own_set, kinks="pointwise")
    assert own_set.method != default.method and own_set.rtol != default.rtol
    # a tolerance the job set itself stays; the others follow the vehicle's solver set
    own = OmegaConf.to_container(compose(["job.task=simulate", "solver.rtol=1e-3"]), resolve=True)
    eff = apply_overrides(own, ovr)["solver"]
    assert (eff["rtol"], eff["atol_q"], eff["method"]) == (1e-3, own_set.atol_q, own_set.method)
    # a variant that selects a set changing only its own group changes nothing else
    cal = apply_overrides(stored, ["vehicle=hsfv1_calibrated"])
    assert cal["solver"] == stored["solver"] and cal["vehicle"]["name"] == "hsfv1_calibrated"

