"""pipeline.design: the designer's tool (docs/design.md).

Rules' minimum lengths against hand computations, the checked quantities
against independent readings of a simulation (the track spring balances the
sum of the wheel forces), bad input refused before any simulation, a design
run end to end with the vehicle model (every file written, the ranking, the
exports read back) and its page in a real browser.
"""
from __future__ import annotations

import csv
import math
import os
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from pipeline.engine.config import compose
from pipeline.design.tool import (candidates, design_config, designer_quantities, is_monotone, rule_lengths, run_design,
                             size_length)

ROOT = Path(__file__).resolve().parents[3]
G = 9.81  # tcsim.constants.GRAVITY
CURVE = ["R=900", "H=0.12", "v=30"]


def cfg(*over, tmp=None):
    extra = [f"runtime.results_dir={tmp}"] if tmp is not None else []
    return compose([*CURVE, "runtime.progress=false", *extra, *over], config_name="design")


# ------------------------------------------------------------------ rules by hand
def test_rule_lengths_against_hand_computation():
    dc, _ = design_config(cfg("model=surrogate"))
    # R = 900 m, H = 0.12 m, v = 30 m/s, s = 1.5 m: a_unb = 30^2/900 - 9.81 * 0.12 / 1.5 = 0.2152 m/s^2,
    # I = 1.5 * 0.2152 / 9.81 = 0.032905 m (= 1.5 * 30^2 / (9.81 * 900) - 0.12)
    a_unb = 1.0 - G * 0.12 / 1.5
    I = 1.5 * 900.0 / (G * 900.0) - 0.12
    assert dc.a_unb == pytest.approx(a_unb, rel=1e-12) and dc.cant_deficiency == pytest.approx(I, rel=1e-12)
    for name, m in (("parabola3", 1.0), ("cosine", math.pi / 2), ("sine", 2.0), ("helmert", 2.0)):
        from tcsim.curves import baseline_shape

        L = rule_lengths(baseline_shape(name), dc)
        assert L["max_slope"] == pytest.approx(m, rel=1e-9)
        assert L["l_f"] == pytest.approx(30 * 0.12 * m / 0.056, rel=1e-9)          # 64.29 m for the parabola
        assert L["l_psi"] == pytest.approx(30 * a_unb * m / 1.0, rel=1e-9)         # 6.456 m
        assert L["l_dDdt"] == pytest.approx(30 * 0.12 * m / 0.050, rel=1e-9)       # 72.00 m
        assert L["l_dIdt"] == pytest.approx(30 * I * m / 0.055, rel=1e-9)          # 17.95 m
        assert L["l_dDds"] == pytest.approx(0.12 * m / 0.00225, rel=1e-9)          # 53.33 m
        assert L["l_min"] == pytest.approx(72.0 * m, rel=1e-9)                     # dD/dt governs here
    # cant deficiency governs at high speed on a small cant: v = 40 m/s, H = 0.05 m -> I = 0.1946 m
    dc2, _ = design_config(compose(["R=900", "H=0.05", "v=40", "model=surrogate"], config_name="design"))
    L = rule_lengths(baseline_shape("parabola3"), dc2)
    I2 = 1.5 * 1600 / (G * 900) - 0.05
    assert L["l_dIdt"] == pytest.approx(40 * I2 / 0.055, rel=1e-9) == L["l_min"]  # 141.5 m > l_dDdt = 40 m


def test_auto_length_is_the_largest_minimum_and_a_short_one_warns_or_stops(tmp_path):
    dc, _ = design_config(cfg("model=surrogate", "shapes=[parabola3,cosine,y1]", "degrees=[6]"))
    l0, sizing, msgs = size_length(dc, candidates(dc)[0])
    # y1 of degree 6 has max g' = 16/9 (PAPER-NOTES §4): l = 72 m * 16/9 = 128 m
    assert l0 == pytest.approx(128.0, rel=1e-6) and set(sizing) == {"parabola3", "cosine", "y1_n6"} and not msgs
    dc, _ = design_config(cfg("model=surrogate", "shapes=[parabola3,cosine]", "l0=100"))
    l0, _, msgs = size_length(dc, candidates(dc)[0])
    assert l0 == 100.0 and len(msgs) == 1 and "cosine" in msgs[0] and "l_dDdt = 113.10 m" in msgs[0]
    with pytest.warns(UserWarning, match="below the minimum length of cosine"):  # warned, and the run goes on
        out = run_design(cfg("model=surrogate", "shapes=[parabola3,cosine]", "l0=100", tmp=tmp_path))
    assert out["l0"] == 100.0 and any("below the minimum length of cosine" in n for n in out["notes"])
    assert {r["candidate"]: r["length_ok"] for r in out["rows"]} == {"parabola3": True, "cosine": False}
    dc, _ = design_config(cfg("model=surrogate", "shapes=[parabola3,cosine]", "l0=100", "strict=true"))
    with pytest.raises(ValueError, match=r"strict=true: l0 = 100 m is below the minimum length of cosine.*l0=auto"):
        size_length(dc, candidates(dc)[0])


def test_monotone_reading_of_shapes():
    from tcsim.curves import PolyCurve, baseline_shape, standard_curve

    for name in ("parabola3", "bloss", "cosine", "sine", "helmert", "viennese"):
        assert is_monotone(baseline_shape(name))
    assert is_monotone(standard_curve(10, "y1")) and is_monotone(standard_curve(8, "y2"))
    # the paper's kind of searched curve: g = x + 0.5 x (1 - x) (3x - 1)... normalised with a dip below zero
    dip = PolyCurve({3: -0.5, 4: 0.5, 5: 0.05}).normalised()
    x = np.linspace(0, 1, 1001)
    assert dip.g(x).min() < 0 and not is_monotone(dip)


# ------------------------------------------------------------------ checked quantities
def _fake(t, s, **hist):
    return types.SimpleNamespace(t=np.asarray(t), s=np.asarray(s), histories=hist)


def test_designer_quantities_on_synthetic_histories():
    t = np.arange(0.0, 10.0, 0.001)
    a = np.clip(0.5 * (t - 2.0), 0.0, 1.0)            # felt acceleration ramps at 0.5 m/s^3 from 2 s to 4 s
    Q0 = 50e3
    Q = np.full((t.size, 4), Q0)
    Q[:, 1] = Q0 * (1 - 0.3 * (np.abs(t - 5.0) < 0.5))  # 30 % unloading for 1 s
    Y = np.zeros((t.size, 4))
    Y[:, 0] = 10e3                                     # lead-left 10 kN outward, lead-right 2 kN: sum Y = 8 kN
    Y[:, 1] = 2e3
    Y[t > 9.99, 2] = 40e3                              # a 40 kN spike over 0.01 s (0.3 m): the 2 m mean reads 6 kN
    res = _fake(t, 30.0 * t, a_felt=a, Q=Q, Y=Y, roll_b=np.full(t.size, math.radians(0.5)))
    q = designer_quantities(res, Q0=Q0, window_m=2.0, comfort_window_s=1.0)
    assert q["a_felt_max"] == pytest.approx(1.0, abs=1e-3) and q["a_felt_raw_max"] == pytest.approx(1.0)
    assert q["jerk_max"] == pytest.approx(0.5, rel=2e-3)   # the ramp's slope, read through the 1 s mean
    assert q["dqq_max"] == pytest.approx(0.3, rel=1e-9)
    assert q["roll_max"] == pytest.approx(0.5, rel=1e-9)
    assert q["yq_max"] == pytest.approx(10e3 / Q0, rel=1e-6)
    assert q["sum_y_max"] == pytest.approx(8.0, rel=1e-6)
    raw = designer_quantities(res, Q0=Q0, window_m=0.0, comfort_window_s=1.0)
    assert raw["sum_y_max"] == pytest.approx(40.0, rel=1e-6) and raw["yq_max"] == pytest.approx(40e3 / Q0)
    with pytest.raises(ValueError, match="Q0 must be > 0"):
        designer_quantities(res, Q0=0.0, window_m=2.0, comfort_window_s=1.0)


@pytest.fixture(scope="module")
def steady_run():
    """The vehicle on R = 900 m, H = 0.12 m at 30 m/s (cosine, l0 = 113.1 m), full histories."""
    import tcsim
    from pipeline.engine.config import load_system

    system = load_system()
    route = tcsim.Route(tcsim.baseline_shape("cosine"), l0=113.1, R=900.0, H=0.12, l_cc=150.0)
    res = tcsim.simulate(route, system, v=30.0)
    assert res.ok, res.reason
    return system, route, res


def test_sum_y_balances_the_track_spring_in_the_circular_curve(steady_run):
    """In the steady circular curve each axle's sum Y = Y_left - Y_right (our reading of the wheel
    forces) pushes its track mass out against the track spring: sum Y = k_y y_track + m_y a_qs,
    a_qs = v^2/R cos(gamma) - g sin(gamma) the quasi-static specific force (MODEL.md §4 track)."""
    system, route, res = steady_run
    tr = system.track
    cc = res.s > route.tc_end + 80.0
    gam = math.asin(0.12 / 1.5)
    a_qs = 30.0**2 / 900.0 * math.cos(gam) - G * math.sin(gam)
    for k in range(2):
        sum_y = res["Y"][cc, 2 * k] - res["Y"][cc, 2 * k + 1]       # + to the left: outward in a right-hand curve
        spring = tr.k_y * res["y_track"][cc, k] - tr.m_y * a_qs      # the track mass's own share felt outward
        assert np.mean(sum_y) > 1e3 and np.mean(sum_y) == pytest.approx(np.mean(spring), rel=0.005)
    q = designer_quantities(res, Q0=system.vehicle.static_wheel_load(), window_m=2.0, comfort_window_s=1.0)
    sum_cc = max(np.mean(res["Y"][cc, 0] - res["Y"][cc, 1]), np.mean(res["Y"][cc, 2] - res["Y"][cc, 3])) / 1e3
    assert q["sum_y_max"] >= sum_cc * 0.999                   # the maximum is at least the plateau
    assert q["a_felt_max"] == pytest.approx(a_qs, rel=0.05)   # the body feels the quasi-static plateau (1 s mean)
    assert q["yq_max"] <= np.max(np.abs(res["YQ"])) + 1e-12   # a sliding mean never exceeds the raw peak


# ------------------------------------------------------------------ bad input
BAD = [
    ("R=-900", r"R must be a finite number > 0 \[m\]"),
    ("v=0", r"v must be a finite number > 0 \[m/s\]"),
    ("H=-0.1", r"H must be a finite number >= 0 \[m\]"),
    ("H=1.6", r"H must be below the rail spacing s_rail = 1.5 m"),
    ("hand=up", r"hand must be one of \['left', 'right'\]"),
    ("l0=-5", r"l0 must be 'auto' or a finite length > 0"),
    ("l0=long", r"l0 must be 'auto' or a length > 0"),
    ("shapes=[cosine,clothoid]", r"unknown shape\(s\) \['clothoid'\] in shapes; allowed: \['parabola3'"),
    ("degrees=[2]", r"degrees must be integers >= 3"),
    ("budget=0", r"budget must be an integer >= 1"),
    ("sizing=spiral", r"sizing must be 'all' or one of the fixed candidates"),
    ("start=y3", r"start must be one of \['y1', 'y2'\]"),
    ("rules.dDdt=0", r"rules.dDdt must be a finite number > 0 \[m/s\]"),
    ("limits.yq=-1", r"limits.yq must be a finite number > 0 \[-\]"),
    ("limits.window_m=-2", r"limits.window_m must be a finite number >= 0"),
    ("vehicle.suspension.k_y=-4e5", r"vehicle.suspension.k_y must be a finite number > 0 N/m; got -400000.0"),
    ("vehicle.suspension.c_y=-1", r"vehicle.suspension.c_y must be a finite number >= 0 N s/m"),
    ("vehicle.body.mass=0", r"vehicle.body.mass must be a finite number > 0 kg"),
    ("vehicle.body.h_cg=-1.5", r"vehicle.body.h_cg must be a finite number > 0 m"),
    ("vehicle.wheelset.I_roll=0", r"vehicle.wheelset.I_roll must be a finite number > 0 kg m\^2"),
    ("track.k_z=-2e8", r"track.k_z must be a finite number > 0 N/m"),
    ("track.c_y=-5e5", r"track.c_y must be a finite number >= 0 N s/m"),
    ("model.qf=QF9", r"model.qf must be one of \['QF1', 'QF1a', 'QF1d'\]"),
    ("optimiser.monotone_grid=0", r"monotone_grid must be an integer >= 1"),
]


@pytest.mark.parametrize("override,message", BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_refused_before_any_simulation(override, message, tmp_path, monkeypatch):
    from pipeline.design import tool as design

    def no_simulation(*a, **k):
        raise AssertionError("a simulation ran before the input was checked")

    monkeypatch.setattr(design.Evaluator, "simulate", no_simulation)
    with pytest.raises(ValueError, match=message):
        run_design(cfg("shapes=[parabola3,cosine]", override, tmp=tmp_path))
    assert not (tmp_path / "design").exists()  # nothing written either


def test_missing_curve_and_physical_zero_damping(tmp_path):
    with pytest.raises(ValueError, match="R is required"):
        run_design(compose(["H=0.12", "v=30"], config_name="design"))
    # MODEL.md's c_x = 0 is a physical damping value: accepted
    dc, p = design_config(cfg("vehicle.suspension.c_x=0", "track.c_z=0"))
    assert p["system"].vehicle.suspension.c_x == 0.0 and p["system"].track.c_z == 0.0
    # the dataclasses themselves refuse the same values (tcsim.vehicle)
    import dataclasses

    from tcsim.vehicle import SuspensionParams
    with pytest.raises(ValueError, match="vehicle.suspension.k_y must be a finite number > 0"):
        dataclasses.replace(p["system"].vehicle.suspension, k_y=-4e5)
    with pytest.raises(ValueError, match="vehicle.suspension.a must be a finite number > 0 m"):
        SuspensionParams(a=float("nan"), b_s=1.0, h_s=0.4, k_x=1.0, k_y=1.0, k_z=1.0, c_x=0.0, c_y=0.0, c_z=0.0)


def test_a_failing_candidate_does_not_stop_the_others(tmp_path, monkeypatch):
    from pipeline.design import tool as design

    real = design.Evaluator.simulate

    def flaky(self, shape, outputs="full"):
        if getattr(shape, "name", "") == "cosine":
            raise RuntimeError("solver exploded (test)")
        return real(self, shape, outputs)

    monkeypatch.setattr(design.Evaluator, "simulate", flaky)
    out = run_design(cfg("model=surrogate", "shapes=[parabola3,cosine,bloss]", tmp=tmp_path))
    rows = {r["candidate"]: r for r in out["rows"]}
    assert rows["cosine"]["status"] == "error" and "solver exploded" in rows["cosine"]["reason"]
    assert rows["cosine"]["rank"] == "" and out["rows"][-1]["candidate"] == "cosine"
    assert {rows["parabola3"]["rank"], rows["bloss"]["rank"]} == {1, 2}
    assert out["chosen"] in ("parabola3", "bloss")
    # the surrogate has no wheel forces: those checks read n/a, they are not passed
    assert rows["bloss"]["yq_max_ok"] == "" and math.isnan(rows["bloss"]["yq_max"])


# ------------------------------------------------------------------ end to end, vehicle model
@pytest.fixture(scope="module")
def design_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("design")
    return run_design(cfg("shapes=[parabola3,cosine,y1,idz1,idz2]", "degrees=[6]", "budget=6", tmp=tmp))


def _read_csv(path: Path) -> list[dict]:
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    keys = [h.split(" [")[0] for h in rows[0]]
    return [dict(zip(keys, r)) for r in rows[1:]]


def test_design_run_writes_every_file_and_ranks_by_the_qf(design_run, steady_run):
    out = design_run["out"]
    for name in ("design.csv", "design.md", "index.html", "alignment.ifc", "stations.csv", "config.yaml",
                 "figures/curvature.png", "figures/cant.png", "figures/acceleration.png", "figures/yq.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 100, name
    assert out.parent.name == "design" and out.name.startswith("R900_H0.12_v30-")  # from the config, not Hydra
    rows = _read_csv(out / "design.csv")
    assert [r["candidate"] for r in rows] == [r["candidate"] for r in design_run["rows"]]
    assert len(rows) == 5 and all(r["status"] == "ok" for r in rows)
    qf = [float(r["QF"]) for r in rows]
    assert qf == sorted(qf) and [int(r["rank"]) for r in rows] == [1, 2, 3, 4, 5]
    assert all(float(r["QF"]) == float(r["QF1d"]) for r in rows)  # model.qf of conf/model/simulation.yaml
    assert design_run["l0"] == pytest.approx(128.0, rel=1e-6)    # y1 of degree 6 sizes it (72 m * 16/9)
    assert all(float(r["l0"]) == pytest.approx(128.0, rel=1e-6) for r in rows)
    for r in rows:  # every optimised polynomial is monotone (monotone: true by default)
        assert r["monotone"] == "true"
        if r["kind"] == "optimised":
            assert float(r["monotone_slack"]) >= -1e-10 and int(r["n_sims"]) <= 7
    chosen = next(r for r in rows if r["pass"] == "true")
    assert design_run["chosen"] == chosen["candidate"]
    # a row's QF is the simulation's: the parabola re-simulated on its own here
    import tcsim
    from pipeline.engine.config import load_system

    par = tcsim.simulate(tcsim.Route(tcsim.Parabola3(), 128.0, 900.0, 0.12), load_system(), v=30.0, outputs="qf")
    assert float(next(r for r in rows if r["candidate"] == "parabola3")["QF1d"]) == pytest.approx(par.qf["QF1d"],
                                                                                                  rel=1e-5)
    md = (out / "design.md").read_text(encoding="utf-8")
    assert md.count("\n| ") >= 5 + 1 + 5 + 3 and "Candidates ranked by QF1d" in md


def test_design_exports_read_back(design_run):
    import ifcopenshell

    from pipeline.design.export import read_stations_csv

    out = design_run["out"]
    model = ifcopenshell.open(str(out / "alignment.ifc"))
    assert len(model.by_type("IfcAlignment")) == 1
    st = read_stations_csv(out / "stations.csv")
    assert st["s"][0] == 0.0 and st["s"][-1] == pytest.approx(50.0 + 128.0 + 100.0)
    assert st["cant"][-1] == pytest.approx(0.12, abs=1e-9)
    assert np.max(np.abs(st["curvature"])) == pytest.approx(1.0 / 900.0, rel=1e-9)
    from lxml import etree

    from pipeline.design.landxml import NS

    al = etree.parse(str(out / "alignment.xml")).getroot().find(f".//{{{NS}}}Alignment")
    assert float(al.get("length")) == pytest.approx(50.0 + 128.0 + 100.0)
    assert al.find(f"{{{NS}}}Cant").findall(f"{{{NS}}}CantStation")[-1].get("appliedCant") == "0.12"
    assert 'href="alignment.xml"' in (out / "index.html").read_text(encoding="utf-8")


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) [px] from the PNG's IHDR chunk (ISO/IEC 15948 §11.2.2), read independently of the browser."""
    import struct

    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR", f"{path} is not a PNG"
    return struct.unpack(">II", head[16:24])


def count_tags(path: Path) -> dict:
    """Start-tag counts of an HTML file (Python's own parser, independent of the browser)."""
    from html.parser import HTMLParser

    counts: dict = {}

    class P(HTMLParser):
        def handle_starttag(self, tag, attrs):
            counts[tag] = counts.get(tag, 0) + 1

    P().feed(path.read_text(encoding="utf-8"))
    return counts


def test_design_page_in_the_browser(design_run):
    sys.path.insert(0, str(Path(__file__).parents[2]))
    from browser import check_page, chromium_or_skip

    binary = chromium_or_skip("the design page test")

    index = design_run["out"] / "index.html"
    page = check_page(index, binary=binary)
    tags = count_tags(index)
    assert page["title"].startswith("tcsim design: R = 900 m")
    assert page["failed_loads"] == [] and page["console_errors"] == []
    assert len(page["images"]) == tags.get("img", 0) == 6   # plan, curvature, cant, cant deficiency, acceleration, Y/Q
    for im in page["images"]:
        assert im["loaded"] and im["complete"], im
        assert (im["naturalWidth"], im["naturalHeight"]) == png_size(index.parent / im["src"]), im["src"]
    assert len(page["tables"]) == tags.get("table", 0) == 6   # the rule tables, the limit profile, its tiers per candidate,
    #                                                             the variants' critical speeds, the ranking
    for t in page["tables"]:
        assert t["visible"] and t["width"] > 0 and t["data_rows"] >= 1, t["heading"]
        assert set(t["cells_per_row"]) == {t["columns"]}, t["heading"]
    (ranked,) = [t for t in page["tables"] if (t["heading"] or "").startswith("Candidates ranked")]
    assert ranked["data_rows"] == 1 + 5  # the limits row and the five candidates


def test_command_line(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    base = [sys.executable, "-m", "pipeline.design", *CURVE, "model=surrogate", "shapes=[parabola3,bloss]",
            f"runtime.results_dir={tmp_path}", "runtime.progress=false"]
    r = subprocess.run(base, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "chosen:" in r.stdout and (tmp_path / "design").is_dir()
    r = subprocess.run(base + ["vehicle.suspension.k_y=-4e5"], cwd=ROOT, env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 2 and "vehicle.suspension.k_y must be a finite number > 0" in r.stderr


def test_design_states_one_recommendation_under_the_physical_reading(design_run):
    """The design names one recommended candidate under the physical reading (QF1d/impulse, the default):
    the best-ranked passing one, its margin over the runner-up from the table's QF values, whether it
    stays the winner under the uncertainty set, and the winner under the paper's reading beside it."""
    rec = design_run["recommendation"]
    ranked = [r for r in design_run["rows"] if r["rank"] != "" and r["pass"]]
    assert rec["reading"] == "QF1d/impulse" and rec["recommended"] == ranked[0]["candidate"]
    assert rec["margin_pct"] == pytest.approx(100 * (ranked[1]["QF"] - ranked[0]["QF"]) / ranked[0]["QF"])
    assert isinstance(rec["robust"], bool) and rec["paper_winner"] in {r["candidate"] for r in design_run["rows"]}
    assert rec["simulations"] >= 5 + 1
    md = (design_run["out"] / "design.md").read_text(encoding="utf-8")
    assert "Recommended under the physical reading (QF1d/impulse)" in md and "the paper's reading" in md


def test_design_lists_each_variants_linear_critical_speed(design_run):
    """Every variant the recommendation re-simulates has its vehicle's linear critical speed in run.json, design.md,
    index.html and critical_speeds.csv; at 30 m/s none is above it (the bogie car's is 34.5 m/s)."""
    import json

    from pipeline.studies.recommend import PAPER_READING, uncertainty_variants

    out = design_run["out"]
    got = json.loads((out / "run.json").read_text())["critical_speeds"]
    assert [r["variant"] for r in got] == [k for k in uncertainty_variants() if k != PAPER_READING]
    bogie = next(r for r in got if r["variant"] == "bogie_car")
    assert bogie["vehicle"] == "cooperrider" and bogie["v_crit"] == pytest.approx(34.5, abs=0.1)
    assert not any(r["above"] for r in got) and not any("critical speed" in n for n in design_run["notes"])
    assert "Linear critical speed of each variant's vehicle" in (out / "design.md").read_text(encoding="utf-8")
    assert "Linear critical speed of each variant" in (out / "index.html").read_text(encoding="utf-8")
    assert len(_read_csv(out / "critical_speeds.csv")) == len(got)


def test_design_tables_carry_p_ct_and_qf2(tmp_path):
    """pipeline.design.tool (R 900 m, H 0.12 m, 30 m/s): every candidate's P_CT and QF2 in design.csv,
    design.md and index.html, equal to tcsim.comfort on the same simulation; with the surrogate
    (no body state) they read n/a."""
    over = ["R=900", "H=0.12", "v=30", "runtime.progress=false", f"runtime.results_dir={tmp_path}",
            "shapes=[parabola3,cosine]"]
    res = run_design(compose(over, config_name="design"))
    with (res["out"] / "design.csv").open(newline="") as fh:
        rows = list(csv.reader(fh))
    keys = [h.split(" [")[0] for h in rows[0]]
    got = {r[keys.index("candidate")]: r for r in rows[1:]}
    assert "P_CT_standing [%]" in rows[0] and "QF2 [m/s^2]" in rows[0]
    from omegaconf import OmegaConf

    from pipeline.engine.config import load_system
    from tcsim.comfort import ComfortParams, transition_comfort
    from tcsim.curves import Parabola3
    from tcsim.simulate import simulate
    from tcsim.track import Route

    route = Route(Parabola3(), res["l0"], 900.0, 0.12, hand="right", l_st=50.0, l_cc=100.0, s_rail=1.5)
    params = ComfortParams(**OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "comfort" / "en12299.yaml"),
                                                    resolve=True))
    ref = transition_comfort(simulate(route, load_system(), v=30.0), route, params)
    row = got["parabola3"]
    for k in ("P_CT_standing", "P_CT_seated", "QF2"):
        assert float(row[keys.index(k)]) == pytest.approx(ref[k], rel=1e-4), k
    md = (res["out"] / "design.md").read_text()
    html = (res["out"] / "index.html").read_text()
    assert "P_CT standing [%]" in md and "QF2 (vertical)" in md and "P_CT seated [%]" in html
    sur = run_design(compose(over + ["model=surrogate", "out=" + str(tmp_path / "sur")], config_name="design"))
    assert all(math.isnan(r["P_CT_standing"]) for r in sur["rows"] if r.get("status") == "ok")
