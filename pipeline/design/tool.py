"""A designer's tool: size and compare the transition of one curve.

    python -m pipeline.design R=900 H=0.12 v=30            # conf/design.yaml; any key overridable
    python -m pipeline.design R=600 H=0.15 v=30.79 hand=left degrees=[8] shapes=[cosine,y1,idz2] l0=150

For a circular curve of radius R [m], cant H [m] and line speed v [m/s]:

1. **Sizing.** Every candidate shape g(x) (the normalised curvature and cant
   law, tcsim.curves) has a minimum length by each rule (docs/design.md):

       l_f    = v H m / f                Table 3 of [1] (tcsim.curves.min_length)
       l_psi  = v |a_unb| m / psi        Table 3 of [1]
       l_dDdt = v H m / (dD/dt)_lim      rate of change of cant [2]
       l_dIdt = v |I| m / (dI/dt)_lim    rate of change of cant deficiency [2]
       l_dDds = H m / (dD/ds)_lim        cant gradient [2]

   with m = max g' (tcsim.curves.max_slope), a_unb = v^2/R - g H / s and
   the cant deficiency I = s v^2 / (g R) - H = s a_unb / g (s the rail-centre
   spacing): along the transition D = H g(x) and I(x) = I g(x), so dD/dt =
   v H g'(x) / l0, dI/dt = v I g'(x) / l0 and dD/ds = H g'(x) / l0 peak
   where g' does. ``l0: auto`` takes the largest minimum over the sizing
   shapes (``sizing: all``: every fixed candidate); a given l0 below it
   warns, or with ``strict: true`` stops before any simulation.
2. **Candidates** at that length: the classic shapes (3rd-degree parabola,
   Bloss, cosine, sine, Helmert, Viennese bend), the standard polynomials
   y1, y2 of the chosen degrees (Table 1 of [1]) and polynomials optimised
   for the chosen QF under IDZ 1-3 (tcsim.optimise, ``monotone: true`` by
   default: curvature and cant rise monotonically). A candidate that fails
   (its optimisation or simulation) gets a row with its status; the others
   go on.
3. **Checks** on the full simulation of each candidate with the vehicle
   (`designer_quantities`): felt lateral acceleration of the body (1 s
   mean) and its jerk, |Y/Q| of every wheel and sum Y per axle (2 m sliding
   means, EN 14363 [3]; Prud'homme's limit alpha (10 + P/3) kN [4]), wheel
   unloading (Q0 - Q)/Q0, body roll; each with its limit (conf/design.yaml)
   and pass/fail, beside the geometric rates and the monotone test of g;
   and the limit profile (``limits=en13803 | tsi_inf | plk``, conf/limits/,
   pipeline.limits): cant, cant deficiency, cant excess at the slowest
   train v_min, dD/dt, dI/dt, dD/ds, transition length, arc and straight
   running times and the small-radius cant cap, each pass / exceptional /
   fail by its speed band; a fail blocks pass.
3a. **The whole curve** (``layout: whole``, tcsim.wholecurve): each
   candidate's full simulation runs straight -> entry -> arc of ``l_arc``
   -> exit (``exit_shape``: the entry mirrored, or its own shape over
   ``l_exit``) -> straight ``l_end`` in one simulation, and every check, QF
   and P_CT is reported per transition (entry, exit); the candidate takes
   the worse of the two.
4. **Files** (results/design/<tag>/, the tag from the config's content):
   design.csv and design.md (the ranked table), index.html (tables and
   figures: curvature, cant, body lateral acceleration and Y/Q along the
   route for the top candidates), alignment.ifc, alignment.xml (LandXML
   1.2) and stations.csv of the chosen candidate (the best-ranked one that
   passes every check; pipeline.export, pipeline.landxml), config.yaml (the
   resolved config).

References
----------
[1] Woznica P., Zboinski K., "Optimisation of polynomial railway transition
    curves of even degrees" (../shared/paper/), Tables 1 and 3, Eq. (5).
[2] EN 13803:2017, Railway applications - Track - Track alignment design
    parameters - Track gauges 1435 mm and wider (cant, cant deficiency and
    their rates of change; the values used are config values).
[3] EN 14363:2016, Railway applications - Testing and Simulation for the
    acceptance of running characteristics of railway vehicles (Y/Q, sum Y,
    2 m sliding means, wheel unloading).
[4] Prud'homme A. (1967), "La resistance de la voie aux efforts
    transversaux exerces par le materiel roulant", Revue Generale des
    Chemins de Fer 86 (sum Y limit 10 + P/3 kN).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from pipeline.design.comfort_columns import COMFORT_COLS, comfort_row
from pipeline.design.inputs import (CHECKS, CLASSIC, CSV_UNITS, GROUPS, LAYOUTS, MODEL_KINDS, RULE_TEXT, RULES,
                                    TRANSITIONS, DesignCfg, LimitsCfg, RulesCfg, design_config, exit_shape_of,
                                    profile_tiers)

from tcsim import sizing as _sizing
from tcsim.assessment import designer_quantities, split_point, transition_qf, transition_windows
from tcsim.constants import GRAVITY
from tcsim.curves import baseline_shape, demand, standard_curve
from tcsim.sizing import is_monotone

__all__ = ["RulesCfg", "LimitsCfg", "DesignCfg", "Candidate", "design_config", "rule_lengths", "candidates",
           "designer_quantities", "is_monotone", "run_design", "profile_tiers", "Evaluator", "CLASSIC", "GROUPS",
           "CSV_UNITS", "LAYOUTS", "MODEL_KINDS", "exit_shape_of"]

# --------------------------------------------------------------------------
# Candidates and length rules
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Candidate:
    """One candidate transition: name (e.g. "cosine", "y1_n8", "idz2_n8"),
    label (for tables), kind "classic" | "standard" | "optimised", degree and
    idz (polynomials; 0 otherwise), shape (None for an optimised polynomial
    until it is optimised)."""

    name: str
    label: str
    kind: str
    degree: int = 0
    idz: int = 0
    shape: Any = None


def candidates(dc: DesignCfg) -> tuple[list[Candidate], list[str]]:
    """(candidates in config order, notes on skipped (degree, IDZ) pairs)."""
    out, notes = [], []
    for s in dc.shapes:
        if s in CLASSIC:
            sh = baseline_shape(s)
            out.append(Candidate(s, sh.name, "classic", shape=sh))
            continue
        for n in dc.degrees:
            if s in ("y1", "y2"):
                if n % 2:
                    if s == "y1":
                        out.append(Candidate(f"y_n{n}", f"standard y (n={n})", "standard", n, 0, standard_curve(n, "y")))
                    else:
                        notes.append(f"y2_n{n}: degree {n} is odd, its only standard curve is y (listed as y_n{n})")
                    continue
                out.append(Candidate(f"{s}_n{n}", f"standard {s} (n={n})", "standard", n, 0, standard_curve(n, s)))
            else:
                idz = int(s[3])
                try:
                    demand(n, idz)
                except ValueError as e:
                    notes.append(f"{s}_n{n}: skipped, {e}")
                    continue
                out.append(Candidate(f"{s}_n{n}", f"optimised IDZ {idz} (n={n})", "optimised", n, idz))
    names = [c.name for c in out]
    dup = sorted({x for x in names if names.count(x) > 1})
    if dup:
        raise ValueError(f"shapes/degrees name the candidate(s) {dup} twice; list each shape and degree once")
    if not out:
        raise ValueError(f"no candidate left: shapes {list(dc.shapes)} with degrees {list(dc.degrees)}; {notes}")
    return out, notes


def rule_lengths(shape, dc: DesignCfg) -> dict:
    """Minimum transition lengths of `shape` by every rule [m] at the
    design's curve and rule limits (tcsim.sizing.rule_lengths): l_f, l_psi,
    l_dDdt, l_dIdt, l_dDds, l_min [m], max_slope [-]."""
    r = dc.rules
    return _sizing.rule_lengths(shape, v=dc.v, R=dc.R, H=dc.H, s_rail=dc.s_rail, f=r.f, psi=r.psi, dDdt=r.dDdt,
                                dIdt=r.dIdt, dDds=r.dDds, g=GRAVITY)


def size_length(dc: DesignCfg, cands: Sequence[Candidate]) -> tuple[float, dict, list[str]]:
    """(l0 [m], rule lengths of the sizing shapes {name: rule_lengths}, warnings).

    l0 = auto: the largest l_min of the sizing shapes (sizing: all = every
    fixed candidate; else the named one). A given l0 below a sizing shape's
    minimum: a warning, or a ValueError with strict."""
    fixed = [c for c in cands if c.shape is not None]
    if dc.sizing == "all":
        sizing = fixed
        if not sizing:  # only optimised polynomials: size by their start curves
            sizing = [Candidate(f"{dc.start}_n{c.degree}", "", "standard", c.degree, 0,
                                standard_curve(c.degree, dc.start if c.degree % 2 == 0 else "y")) for c in cands]
    else:
        sizing = [c for c in fixed if c.name == dc.sizing]
        if not sizing:
            raise ValueError(f"sizing must be 'all' or one of the fixed candidates {[c.name for c in fixed]}; "
                             f"got {dc.sizing!r}")
    lengths = {c.name: rule_lengths(c.shape, dc) for c in sizing}
    need = max(v["l_min"] for v in lengths.values())
    msgs: list[str] = []
    if dc.l0 == "auto":
        return need, lengths, msgs
    l0 = float(dc.l0)
    for name, L in lengths.items():
        short = [f"{RULE_TEXT[r][0]} = {L[RULE_TEXT[r][0]]:.2f} m" for r in RULES if l0 < L[RULE_TEXT[r][0]] - 1e-9]
        if short:
            msgs.append(f"l0 = {l0:g} m is below the minimum length of {name}: {', '.join(short)}")
    if msgs and dc.strict:
        raise ValueError("strict=true: " + "; ".join(msgs) + f" (give l0 >= {need:.2f} m, or l0=auto)")
    return l0, lengths, msgs


# --------------------------------------------------------------------------
# The run
# --------------------------------------------------------------------------
class Evaluator:
    """Simulations of shapes on the design's route (vehicle or surrogate):
    `route(shape)` (tcsim.track.Route: straight, transition, l_cc of arc;
    the optimiser's route), `full_route(shape)` (the route of a candidate's
    full simulation: the whole curve, tcsim.wholecurve.WholeCurve, with
    layout: whole), `simulate(shape, outputs)` (outputs "full" on
    full_route, "qf" on route), and the count of simulations n_sims."""

    def __init__(self, dc: DesignCfg, l0: float, params: dict):
        from tcsim.track import Route

        self.dc, self.l0, self.model, self.system = dc, l0, params["model"], params["system"]
        self.l_exit = float(l0 if dc.l_exit == "auto" else dc.l_exit)
        self.exit_shape = exit_shape_of(dc.exit_shape)
        self.Route = Route
        self.n_sims = 0

    def route(self, shape):
        dc = self.dc
        return self.Route(shape, self.l0, dc.R, dc.H, hand=dc.hand, l_st=dc.l_st, l_cc=dc.l_cc, s_rail=dc.s_rail,
                          name=f"design R={dc.R:g} m")

    def full_route(self, shape):
        dc = self.dc
        if not dc.whole:
            return self.route(shape)
        from tcsim.wholecurve import WholeCurve

        return WholeCurve(shape, self.l0, dc.R, dc.H, hand=dc.hand, l_st=dc.l_st, l_cc=dc.l_arc, s_rail=dc.s_rail,
                          name=f"design R={dc.R:g} m (whole curve)", exit_shape=self.exit_shape, l_exit=self.l_exit,
                          l_end=dc.l_end)

    def simulate(self, shape, outputs: str = "full"):
        self.n_sims += 1
        route = self.full_route(shape) if outputs == "full" else self.route(shape)
        if self.model["kind"] == "surrogate":
            from pipeline.engine.surrogate import simulate_surrogate

            return simulate_surrogate(route, v=self.dc.v, f_body=self.model["f_body"], zeta=self.model["zeta"],
                                      dt=self.model["dt"])
        from tcsim.simulate import simulate

        window = (route.tc_start, route.tc_end + self.dc.qf_tail) if self.dc.whole else None
        return simulate(route, self.system, v=self.dc.v, outputs=outputs, qf_window=window)


def _limit_values(dc: DesignCfg, Q0: float | None) -> dict:
    """Limit of every check column, in the column's unit."""
    lim = dc.limits
    P = 2.0 * Q0 / 1e3 if Q0 else math.nan  # static axle load [kN]
    return {"dDdt_max": dc.rules.dDdt * 1e3, "dIdt_max": dc.rules.dIdt * 1e3, "dDds_max": dc.rules.dDds * 1e3,
            "a_felt_max": lim.a_felt, "jerk_max": lim.jerk, "yq_max": lim.yq,
            "sum_y_max": lim.sum_y_alpha * (10.0 + P / 3.0),                     # Prud'homme [4]
            "dqq_max": lim.dqq, "roll_max": lim.roll}


def _evaluate(c: Candidate, ev: Evaluator, dc: DesignCfg, params: dict, limits: dict, Q0, bar) -> tuple[dict, Any]:
    """(row, full result) of one candidate; raises on failure (caught by the caller)."""
    from tcsim.optimise import curve_objective, optimise

    t0 = time.perf_counter()
    qf = params["model"]["qf"]
    row: dict = {"candidate": c.name, "label": c.label, "kind": c.kind, "degree": c.degree or "", "idz": c.idz or ""}
    shape, opt = c.shape, None
    if c.kind == "optimised":
        dem = demand(c.degree, c.idz)
        start = dc.start if c.degree % 2 == 0 else "y"
        obj = curve_objective(lambda curve: ev.simulate(curve, outputs="qf"), dem, qf=qf, name=c.name)

        def cb(e):
            if bar is not None:
                bar.set_postfix_str(f"{c.name}: simulation {e.index + 1}, best {qf} "
                                    f"{min(h.objective for h in opt_hist + [e]):.5f}", refresh=False)
            opt_hist.append(e)

        opt_hist: list = []
        opt = optimise(obj, dem, start, params=params["optimiser"], callback=cb)
        shape = dataclasses.replace(opt.curve, name=c.label)
        row.update(n_sims=opt.n_evaluations + 1, opt_ratio=opt.ratio, opt_converged=opt.converged,
                   opt_reason=opt.reason, monotone_slack=opt.monotone_slack if opt.monotone_slack is not None else "",
                   coefficients=json.dumps({f"A{p}": float(a) for p, a in zip(opt.powers, opt.A_best)}))
        if opt.status_best != "ok":
            raise RuntimeError(f"optimisation found no successful simulation ({opt.status_best}): {opt.reason}")
    else:
        row["n_sims"] = 1
        if c.kind == "standard":
            row["coefficients"] = json.dumps({f"A{p}": float(a) for p, a in shape.coeffs.items()})
    res = ev.simulate(shape, outputs="full")
    row["status"], row["reason"] = res.status, res.reason
    route = ev.full_route(shape)
    if not dc.whole:
        val = _transition_values(res, route, dc, params, limits, Q0, shape=shape, length=ev.l0, from_run=True)
        row.update(val)
        row["monotone"] = is_monotone(shape)
    else:
        per = {"entry": _transition_values(res, route, dc, params, limits, Q0, shape=shape, length=ev.l0,
                                           transition="entry"),
               "exit": _transition_values(res, route, dc, params, limits, Q0, shape=route.out_shape,
                                          length=route.lx, transition="exit")}
        row.update(_combine(per))
        row["monotone"] = is_monotone(shape) and is_monotone(route.out_shape)
        row["exit_shape"] = "mirror" if ev.exit_shape is None else route.out_shape.name
        row["l_exit"] = route.lx
    row["l0"] = ev.l0
    row["QF"] = row[qf]
    if dc.whole:
        for tr in TRANSITIONS:
            row[f"QF_{tr}"] = row[f"{qf}_{tr}"]
    # the cant of the circular curve within the limit profile's exceptional tier (beyond it no shape can pass)
    row["cant_ok"] = row.get("cant_tier", "pass") != "fail"
    ok_all = row["length_ok"] and row["monotone"] and row["cant_ok"]
    for k in CHECKS:
        if row[f"{k}_ok"] != "":  # "" marks n/a
            ok_all = ok_all and row[f"{k}_ok"]
    row["pass"] = bool(ok_all and res.status == "ok" and row["limits_pass"])
    row["wall_s"] = time.perf_counter() - t0
    return row, (shape, res)


#: per-transition values of a whole curve that combine by their largest value
_WORST = ("QF1", "QF1a", "QF1d", *COMFORT_COLS, *CHECKS, "a_felt_raw_max", "l_min", "l_f", "l_psi", "l_dDdt",
          "l_dIdt", "l_dDds", "max_slope")
_TIER_ORDER = {"pass": 0, "exceptional": 1, "fail": 2}


def _transition_values(res, route, dc: DesignCfg, params: dict, limits: dict, Q0, *, shape, length: float,
                       transition: str = "entry", from_run: bool = False) -> dict:
    """The row values of one transition of a full run: its length rules, QF
    readings (from the integrator with from_run, else over its window from the
    histories, tcsim.assessment.transition_qf), P_CT and QF2, every check with
    its limit and verdict (the dynamic ones over its stretch of the run: up to
    the middle of the arc for the entry, from there for the exit) and the limit
    profile's tiers."""
    L = rule_lengths(shape, dc)
    m = L["max_slope"]
    out = {**{k: L[k] for k in ("l_f", "l_psi", "l_dDdt", "l_dIdt", "l_dDds", "l_min")}, "max_slope": m,
           "length_ok": bool(length >= L["l_min"] - 1e-9)}
    ok = res.status == "ok"
    if from_run:
        out.update({k: float(res.qf.get(k, math.nan)) for k in ("QF1", "QF1a", "QF1d")})
        out.update(comfort_row(res, route, params["comfort"]))  # EN 12299's P_CT and QF2 (pipeline.comfort)
        s_range = None
    else:
        window = transition_windows(route, dc.qf_tail)[transition]
        if ok and len(res.s):
            window = (window[0], min(window[1], float(res.s[-1])))   # within the run's samples
        out.update(transition_qf(res, *window) if ok and len(res.t) > 2 else dict.fromkeys(("QF1", "QF1a", "QF1d"),
                                                                                            math.nan))
        out.update(comfort_row(res, route, params["comfort"], transition=route.transitions[transition],
                               qf_window=window))
        cuts = split_point(route)
        k = list(route.transitions).index(transition)
        s_range = (cuts[k - 1] if k > 0 else -math.inf, cuts[k] if k < len(cuts) else math.inf)
    geo = _sizing.transition_rates(v=dc.v, H=dc.H, I=dc.cant_deficiency, m=m, l0=length)
    dyn = designer_quantities(res, Q0=Q0 or 1.0, window_m=dc.limits.window_m,
                              comfort_window_s=dc.limits.comfort_window_s, s_range=s_range) if ok else {}
    vals = {**geo, **{k: dyn.get(k, math.nan) for k in CHECKS if k not in geo}}
    if Q0 is None:  # surrogate: no wheel forces
        for k in ("yq_max", "sum_y_max", "dqq_max", "roll_max"):
            vals[k] = math.nan
    out["a_felt_raw_max"] = dyn.get("a_felt_raw_max", math.nan)
    for k in CHECKS:
        v, lim = vals[k], limits[k]
        out[k], out[f"{k}_lim"] = v, lim
        out[f"{k}_ok"] = bool(v <= lim * (1.0 + 1e-9)) if math.isfinite(v) else ""  # "" = not available (n/a)
    if dc.whole:
        l_side = dc.l_st if transition == "entry" else dc.l_end
        out.update(profile_tiers(dc, params["profile"], length, m, l_st=l_side, l_cc=dc.l_arc))
    else:
        out.update(profile_tiers(dc, params["profile"], length, m))
    return out


def _combine(per: dict) -> dict:
    """One row of a whole curve from its transitions' values: every value
    also as "<key>_<transition>"; the row's own value is the worse
    transition's (the largest QF, maximum and rule length; a check passes and
    a length is long enough where both do; the worse tier of each quantity)."""
    out = {}
    for name, val in per.items():
        for k, x in val.items():
            if k != "tiers":
                out[f"{k}_{name}"] = x
        out[f"tiers_{name}"] = val["tiers"]
    first = next(iter(per.values()))
    for k in _WORST:
        xs = [val[k] for val in per.values() if isinstance(val.get(k), float) and math.isfinite(val[k])]
        out[k] = max(xs) if xs else math.nan
    out["length_ok"] = all(val["length_ok"] for val in per.values())
    for k in CHECKS:
        out[f"{k}_lim"] = first[f"{k}_lim"]
        oks = [val[f"{k}_ok"] for val in per.values() if val[f"{k}_ok"] != ""]
        out[f"{k}_ok"] = all(oks) if oks else ""
    tiers = {}
    for q in first["tiers"]:
        tiers[q] = max((val["tiers"][q] for val in per.values()), key=lambda t: _TIER_ORDER.get(t["tier"], 0))
    out["tiers"] = tiers
    out.update({f"{q}_tier": t["tier"] for q, t in tiers.items()})
    out["limits_profile"] = first["limits_profile"]
    out["limits_pass"] = all(val["limits_pass"] for val in per.values())
    out["limits_exceptional"] = " ".join(q for q, t in tiers.items() if t["tier"] == "exceptional")
    if any("comfort_reason" in val for val in per.values()):
        out["comfort_reason"] = "; ".join(f"{n}: {val['comfort_reason']}" for n, val in per.items()
                                          if "comfort_reason" in val)
    return out


def _tag(plain: dict) -> str:
    keep = {k: v for k, v in plain.items() if k not in ("runtime", "out", "hydra")}
    h = hashlib.sha256(json.dumps(keep, sort_keys=True, default=str).encode()).hexdigest()[:10]
    return f"R{plain['R']:g}_H{plain['H']:g}_v{plain['v']:g}-{h}"


def _rank(rows: list[dict]) -> list[dict]:
    ok = sorted([r for r in rows if r.get("status") == "ok" and math.isfinite(r.get("QF", math.nan))],
                key=lambda r: r["QF"])
    bad = [r for r in rows if r not in ok]
    for i, r in enumerate(ok, 1):
        r["rank"] = i
    for r in bad:
        r["rank"] = ""
    return ok + bad


def run_design(cfg, progress: bool | None = None) -> dict:
    """Run a design (module docstring) from a composed conf/design.yaml.

    Returns dict: out (folder), rows (ranked, dicts of design.csv), chosen
    (candidate name or None), l0 [m], files {name: path}, notes, wall_s.
    Raises ValueError for bad input before any simulation.
    """
    t0 = time.perf_counter()
    dc, params = design_config(cfg)
    plain = params["plain"]
    cands, notes = candidates(dc)
    l0, sizing, msgs = size_length(dc, cands)
    for m in msgs:
        warnings.warn(m, stacklevel=2)
    notes = list(msgs) + notes
    if dc.cant_deficiency > 0 and dc.cant_deficiency > dc.limits.cant_deficiency:
        notes.append(f"cant deficiency I = {dc.cant_deficiency * 1e3:.1f} mm exceeds limits.cant_deficiency = "
                     f"{dc.limits.cant_deficiency * 1e3:.0f} mm")
    if -dc.cant_deficiency > dc.limits.cant_deficiency:
        notes.append(f"cant excess {-dc.cant_deficiency * 1e3:.1f} mm exceeds limits.cant_deficiency = "
                     f"{dc.limits.cant_deficiency * 1e3:.0f} mm (read as the cant-excess limit too)")
    if dc.H > dc.limits.cant:
        notes.append(f"cant H = {dc.H * 1e3:.0f} mm exceeds limits.cant = {dc.limits.cant * 1e3:.0f} mm")
    system = params["system"]
    Q0 = system.vehicle.static_wheel_load() if system is not None else None
    limits = _limit_values(dc, Q0)
    out = Path(plain["runtime"]["results_dir"]) / "design" / _tag(plain) if dc.out == "auto" else Path(dc.out)
    out.mkdir(parents=True, exist_ok=True)
    ev = Evaluator(dc, l0, params)
    show = plain["runtime"].get("progress", True) if progress is None else progress
    rows, sims = [], {}
    from tqdm.auto import tqdm

    bar = tqdm(cands, desc="design", unit="candidate", disable=not show, file=sys.stderr)
    for c in bar:
        bar.set_postfix_str(c.name, refresh=False)
        try:
            row, sim = _evaluate(c, ev, dc, params, limits, Q0, bar)
            sims[c.name] = sim
        except Exception as e:  # noqa: BLE001 -- one failing candidate must not stop the others
            row = {"candidate": c.name, "label": c.label, "kind": c.kind, "degree": c.degree or "",
                   "idz": c.idz or "", "status": "error", "reason": f"{type(e).__name__}: {e}", "pass": False,
                   "l0": l0, "QF": math.nan}
        rows.append(row)
    bar.close()
    rows = _rank(rows)
    from pipeline.studies.recommend import design_recommendation

    rec = design_recommendation(rows, sims, ev, params)   # the physical reading's pick, its robustness
    crit = []
    if params["model"]["kind"] == "vehicle":              # each variant's vehicle against its critical speed
        from pipeline.design.critical import critical_speeds, flag_lines
        from pipeline.engine.config import contact_cache_dir

        crit = critical_speeds(plain, dc.v, cache_dir=contact_cache_dir(plain["runtime"]["results_dir"]))
        notes = flag_lines(crit) + notes
    notes = rec["lines"] + notes
    passing = [r for r in rows if r["rank"] != "" and r.get("pass")]
    chosen = passing[0] if passing else next((r for r in rows if r["rank"] != "" and r.get("cant_ok", True)), None)
    if not passing and rows and not any(r.get("cant_ok", True) for r in rows):
        q = params["profile"].quantities.get("cant")
        lim = f": exceptional {q.band(dc.v * 3.6).exceptional:g} mm" if q is not None else ""
        notes.append(f"no alignment exported: the cant H = {dc.H * 1e3:.0f} mm exceeds the limit profile's cant "
                     f"(limits={params['profile'].name}{lim}), a check no candidate can pass")
    ended = sorted({r.get("status") for r in rows} - {"ok", "error", None})
    if rows and all(r.get("status") not in ("ok", "error") for r in rows):
        notes.append(f"every candidate's run ended {' / '.join(ended)} at v = {dc.v:g} m/s: the vehicle "
                     f"({params['system'].vehicle.name}) may be above its critical speed there; `tcsim simulate "
                     f"critical-speed vehicle={params['system'].vehicle.name}` gives it")
    if chosen is not None and not passing:
        notes.append(f"no candidate passes every check; the exported alignment is the best-ranked one, "
                     f"{chosen['candidate']}")
    from pipeline.design.page import write_outputs

    files = write_outputs(out, dc, params, rows, sims, sizing, l0, chosen, notes, ev, critical=crit)
    wall = time.perf_counter() - t0
    from pipeline.design.critical import as_json

    (out / "run.json").write_text(json.dumps({"wall_s": wall, "simulations": ev.n_sims, "l0": l0,
                                              "chosen": chosen["candidate"] if chosen else None,
                                              "critical_speeds": as_json(crit)}, indent=1))
    return {"out": out, "rows": rows, "chosen": chosen["candidate"] if chosen else None, "l0": l0,
            "files": files, "notes": notes, "wall_s": wall, "simulations": ev.n_sims, "recommendation": rec,
            "critical_speeds": crit}


# --------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------
def _print_summary(res: dict) -> None:
    from pipeline.design.page import fmt as _fmt

    print(f"pipeline.design: l0 = {res['l0']:.2f} m, {len(res['rows'])} candidates, {res['simulations']} simulations, "
          f"{res['wall_s']:.0f} s; chosen: {res['chosen']}")
    for r in res["rows"][:10]:
        print(f"  {str(r['rank']):>2} {r['candidate']:<12} {r.get('status', ''):<8} QF {_fmt(r.get('QF', math.nan), 4):<8} "
              f"pass {r.get('pass')}"
              + ("".join(f" | {tr}: QF {_fmt(r.get(f'QF_{tr}', math.nan), 4)}" for tr in TRANSITIONS)
                 if f"QF_{TRANSITIONS[0]}" in r else ""))
    for n in res["notes"]:
        print(f"  note: {n}")
    print(f"  -> {res['out']}/index.html")


def _hydra_main():
    import hydra

    @hydra.main(config_path="../../conf", config_name="design", version_base="1.3")
    def main(cfg) -> None:
        try:
            res = run_design(cfg)
        except ValueError as e:
            print(f"pipeline.design: invalid input: {e}", file=sys.stderr)
            raise SystemExit(2) from None
        _print_summary(res)
        if res["chosen"] is None:
            raise SystemExit(1)

    return main


if __name__ == "__main__":
    _hydra_main()()
