"""The design page and tables of a design run (pipeline.design): design.csv,
design.md, index.html with its figures (plan, curvature, cant, cant
deficiency along the route; felt lateral acceleration and Y/Q of the top
candidates), and the exported alignment files of the chosen candidate
(alignment.ifc, alignment.xml, stations.csv; pipeline.export,
pipeline.landxml). docs/design.md describes every table.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from pipeline.design.comfort_columns import COMFORT_COLS
from pipeline.design.inputs import CHECKS, CSV_UNITS, RULE_TEXT, RULES, DesignCfg, profile_tiers

from tcsim.constants import GRAVITY

__all__ = ["write_outputs", "md_table", "fmt"]


#: the quantities of the limit profiles and the small-radius cap (pipeline.limits)
_PROFILE_QUANTITIES = ("cant", "cant_deficiency", "cant_excess", "dDdt", "dIdt", "dDds", "transition_length",
                       "arc_time", "straight_time", "cant_small_radius")
_CSV_COLS = (["rank", "candidate", "label", "kind", "degree", "idz", "status", "QF", "QF1", "QF1a", "QF1d",
              *COMFORT_COLS, "l0",
              "l_f", "l_psi", "l_dDdt", "l_dIdt", "l_dDds", "l_min", "length_ok", "max_slope", "monotone",
              "cant_ok"]
             + [x for k in CHECKS for x in (k, f"{k}_lim", f"{k}_ok")]
             + ["limits_profile"] + [f"{q}_tier" for q in _PROFILE_QUANTITIES] + ["limits_pass", "limits_exceptional"]
             + ["a_felt_raw_max", "pass", "n_sims", "wall_s", "opt_ratio", "opt_converged", "monotone_slack",
                "coefficients", "reason", "opt_reason"])


#: the per-transition columns of a whole curve's design.csv ("<key>_<transition>")
_PER_TRANSITION = ("QF1", "QF1a", "QF1d", *COMFORT_COLS, "l_min", "length_ok", "max_slope",
                   *[x for k in CHECKS for x in (k, f"{k}_ok")], "limits_pass", "limits_exceptional")


def _csv(rows: list[dict], path: Path, qf: str) -> None:
    import csv

    cols = list(_CSV_COLS)
    if any("QF1_entry" in r for r in rows):
        cols += ["exit_shape", "l_exit"] + [f"{k}_{tr}" for tr in ("entry", "exit") for k in _PER_TRANSITION]

    def unit(c):
        base = c.rsplit("_", 1)[0] if c.endswith(("_entry", "_exit")) else c
        return CSV_UNITS.get(c, CSV_UNITS.get(base, "m" if c == "l_exit" else None))

    tmp = path.with_name(f".{path.name}.part")
    with tmp.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([f"{c} [{unit(c)}]" if unit(c) else c for c in cols])
        for r in rows:
            w.writerow([_cell(r.get(c, "")) for c in cols])
    tmp.replace(path)


def _cell(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.6g}"
    return str(v)


def fmt(v, nd=3) -> str:
    if isinstance(v, float) and math.isfinite(v):
        return f"{v:.{nd}g}" if abs(v) < 1e4 else f"{v:.0f}"
    return "n/a"


def _md_table(rows: list[dict], qf: str) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the ranked table (design.md, index.html): failed checks marked ' ✗'."""
    comfort = [f"{lab} [{unit.replace('^2', '²')}]" for lab, unit in COMFORT_COLS.values()]
    head = ["rank", "candidate", f"{qf} [m/s²]", *comfort, "l_min [m]"] \
        + [f"{CHECKS[k][0]} [{CHECKS[k][1]}]" for k in CHECKS] + ["monotone", "pass"]
    lim_row = ["", "limit", "", *["" for _ in COMFORT_COLS], ""]
    if rows:
        ref = next((r for r in rows if f"{next(iter(CHECKS))}_lim" in r), None)
        lim_row += [fmt(ref[f"{k}_lim"]) if ref else "" for k in CHECKS]
    lim_row += ["yes", ""]
    body = [lim_row]
    for r in rows:
        if r.get("status") != "ok" or "l_min" not in r:
            body.append([str(r.get("rank", "")), r["candidate"], r.get("status", "error"), *["" for _ in COMFORT_COLS], ""]
                        + ["" for _ in CHECKS] + ["", "no"])
            continue
        cells = [str(r["rank"]), r["candidate"], fmt(r["QF"], 4), *[fmt(r.get(k, math.nan)) for k in COMFORT_COLS],
                 fmt(r["l_min"], 4) + ("" if r["length_ok"] else " ✗")]
        for k in CHECKS:
            ok = r.get(f"{k}_ok")
            cells.append(fmt(r[k]) + (" ✗" if ok is False else ""))
        cells += ["yes" if r["monotone"] else "no ✗", "yes" if r["pass"] else "no"]
        body.append(cells)
    return head, body


def write_outputs(out: Path, dc: DesignCfg, params: dict, rows, sims, sizing, l0, chosen, notes, ev,
                  critical: list[dict] | None = None) -> dict:
    """Every file of a design (pipeline.design.tool, step 4); critical: the rows of pipeline.design.critical
    (each variant's vehicle against its linear critical speed), a table of design.md and index.html and
    critical_speeds.csv."""
    from omegaconf import OmegaConf

    qf = params["model"]["qf"]
    files = {}
    files["config.yaml"] = out / "config.yaml"
    files["config.yaml"].write_text(OmegaConf.to_yaml(OmegaConf.create(params["plain"])))
    files["design.csv"] = out / "design.csv"
    _csv(rows, files["design.csv"], qf)
    head, body = _md_table(rows, qf)
    intro = _intro_lines(dc, params, sizing, l0, chosen)
    tables = _rule_tables(dc, sizing) + _profile_tables(dc, params["profile"], rows, l0)
    if dc.whole:
        tables.append(_transition_table(rows, qf))
    if critical:
        from pipeline.design.critical import table as critical_table, write_csv

        tables.append(critical_table(critical))
        files["critical_speeds.csv"] = write_csv(critical, out / "critical_speeds.csv")
    md = [f"# {'Whole-curve' if dc.whole else 'Transition'} design: R = {dc.R:g} m, H = {dc.H * 1e3:g} mm, v = {dc.v:g} m/s ({dc.hand}-hand)", ""]
    md += [ln for x in intro for ln in (x, "")]
    for heading, th, tr in tables:
        md += [f"## {heading}", ""] + _md_block(th, tr) + [""]
    md += [f"## Candidates ranked by {qf}", ""] + _md_block(head, body)
    md += ["", f"Ranked by {qf} (lower is better); ✗ marks a value beyond its limit (conf/design.yaml); n/a: "
           "not available from the model. Failed candidates are listed last with their status (design.csv: reason). "
           "pass also needs no fail in the limit profile (table above; an exceptional tier is allowed and named)."]
    if notes:
        md += ["", "Notes:", ""] + [f"- {n}" for n in notes]
    files["design.md"] = out / "design.md"
    files["design.md"].write_text("\n".join(md) + "\n", encoding="utf-8")
    figs = _figures(out, dc, rows, sims, ev)
    files.update(figs)
    if chosen is not None:
        from pipeline.design.export import write_ifc, write_stations_csv

        shape = sims[chosen["candidate"]][0]
        route = ev.full_route(shape)             # the whole curve with layout: whole
        try:
            files["alignment.ifc"] = write_ifc(route, out / "alignment.ifc",
                                               name=f"tcsim design {chosen['candidate']}", v=dc.v)["path"]
        except Exception as e:  # noqa: BLE001 -- the tables stay useful without the IFC file
            notes.append(f"alignment.ifc not written: {type(e).__name__}: {e}")
        from pipeline.design.landxml import write_landxml

        files["alignment.xml"] = write_landxml(route, out / "alignment.xml", name=f"tcsim design {chosen['candidate']}",
                                               v=dc.v, step=float(params["plain"].get("landxml_step", 1.0)))["path"]
        files["stations.csv"] = write_stations_csv(route, out / "stations.csv")
    files["index.html"] = out / "index.html"
    files["index.html"].write_text(_html(dc, qf, intro, tables, head, body, figs, files, notes), encoding="utf-8")
    return files


def md_table(rows: list[dict], qf: str) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the ranked table (design.md, index.html)."""
    return _md_table(rows, qf)


def _transition_table(rows: list[dict], qf: str) -> tuple[str, list[str], list[list[str]]]:
    """(heading, header, rows) of a whole curve's values per transition:
    QF readings, comfort and every check of the entry and of the exit."""
    keys = ["QF1", "QF1a", "QF1d", *COMFORT_COLS, *CHECKS]
    head = ["candidate", "transition", "shape", "length [m]", "l_min [m]"] + \
        [f"{k} [{CSV_UNITS.get(k, '-').replace('^2', '²').replace('^3', '³')}]" for k in keys] + ["limits", "checks"]
    body = []
    for r in rows:
        if "QF1_entry" not in r:
            continue
        for tr in ("entry", "exit"):
            cells = [r["candidate"], tr, r["candidate"] if tr == "entry" or r.get("exit_shape") == "mirror"
                     else str(r.get("exit_shape", "")),
                     fmt(r["l0"] if tr == "entry" else r.get("l_exit", r["l0"]), 5),
                     fmt(r[f"l_min_{tr}"], 5) + ("" if r[f"length_ok_{tr}"] else " ✗")]
            for k in keys:
                ok = r.get(f"{k}_ok_{tr}")
                cells.append(fmt(r.get(f"{k}_{tr}", math.nan), 4) + (" ✗" if ok is False else ""))
            oks = [r.get(f"{k}_ok_{tr}") for k in CHECKS]
            cells += ["pass" if r[f"limits_pass_{tr}"] else "fail",
                      "fail" if any(o is False for o in oks) or not r[f"length_ok_{tr}"] else "pass"]
            body.append(cells)
    return (f"Per transition (one simulation of the whole curve; QF over [transition start, end + tail], the "
            f"checks over the half of the run that holds the transition; ranked by the worse of the two {qf})",
            head, body)


def _intro_lines(dc: DesignCfg, params: dict, sizing: dict, l0: float, chosen) -> list[str]:
    how = ("auto: the largest rule minimum of " + ", ".join(sizing)) if dc.l0 == "auto" else "given"
    return [f"Cant D = {dc.H * 1e3:.1f} mm (limit {dc.limits.cant * 1e3:.0f} mm), cant deficiency "
            f"I = s v²/(gR) - D = {dc.cant_deficiency * 1e3:.1f} mm (limit {dc.limits.cant_deficiency * 1e3:.0f} mm), "
            f"unbalanced acceleration a_unb = {dc.a_unb:.3f} m/s²; cant excess at the slowest train v_min = "
            f"{dc.v_min:g} m/s ({dc.v_min * 3.6:.0f} km/h): E = D - s v_min²/(gR) = "
            f"{(dc.H - dc.s_rail * dc.v_min**2 / (GRAVITY * dc.R)) * 1e3:.1f} mm. Limit profile: "
            f"{params['profile'].name} (limits=<name>, conf/limits/).",
            f"Transition length l0 = {l0:.2f} m ({how})."
            + (f" Whole curve (layout=whole), one simulation: straight {dc.l_st:g} m, entry l0, circular arc "
               f"{dc.l_arc:g} m, exit {'mirrored' if dc.exit_shape == 'mirror' else dc.exit_shape} over "
               f"{'l0' if dc.l_exit == 'auto' else f'{float(dc.l_exit):g} m'}, straight {dc.l_end:g} m; every "
               f"check and QF per transition, QF windows to {dc.qf_tail:g} m past each transition."
               if dc.whole else ""),
            f"Vehicle: {params['plain']['vehicle'].get('name', '?')} ({params['model']['kind']} model), QF reading "
            f"{params['model']['qf']}; optimiser {params['optimiser'].method}, budget {dc.budget} simulations, "
            f"monotone {'on' if params['optimiser'].monotone else 'off'}.",
            f"Chosen (best-ranked candidate passing every check): {chosen['candidate'] if chosen else 'none'}."]


def _rule_tables(dc: DesignCfg, sizing: dict) -> list[tuple[str, list[str], list[list[str]]]]:
    """(heading, header, rows) of the rules and of the sizing shapes' minimum lengths."""
    from pipeline.design.limits import binding_text, implied_rules

    r = dc.rules
    implied = implied_rules(f=r.f, psi=r.psi, dDdt=r.dDdt, dIdt=r.dIdt, s_rail=dc.s_rail, g=GRAVITY)
    rules = [[f"{RULE_TEXT[k][0]}: {RULE_TEXT[k][1]}", f"{getattr(dc.rules, k):g} {RULE_TEXT[k][2]}", RULE_TEXT[k][3],
              binding_text(k, implied[k]) if k in implied else "can bind"] for k in RULES]
    cols = [RULE_TEXT[k][0] for k in RULES]
    lengths = [[n, f"{L['max_slope']:.4g}"] + [f"{L[c]:.2f}" for c in cols] + [f"{L['l_min']:.2f}"]
               for n, L in sizing.items()]
    return [("Length rules (l = v X max g' / limit)", ["rule", "limit", "source", "binds"], rules),
            ("Minimum lengths of the sizing shapes", ["shape", "max g' [-]"] + [f"{c} [m]" for c in cols]
             + ["l_min [m]"], lengths)]


_PER_CANDIDATE = ("dDdt", "dIdt", "dDds", "transition_length")


def _profile_tables(dc: DesignCfg, profile, rows: list[dict],
                    l0: float) -> list[tuple[str, list[str], list[list[str]]]]:
    """(heading, header, rows) of the limit profile (every quantity it sets:
    value, tiers, band, clause, status, source) and of the tiers per
    candidate (pass / exceptional / fail; a fail blocks the candidate)."""
    from pipeline.design.limits import QUANTITIES

    ref = profile_tiers(dc, profile, l0, 1.0)["tiers"]  # limits and the candidate-independent values
    lim_rows = []
    for k, t in ref.items():
        desc = QUANTITIES[k][2] if k in QUANTITIES else "cant D against the small-radius cap (R - offset) / divisor"
        word = "<=" if t["kind"] == "max" else ">="
        val = "per candidate" if k in _PER_CANDIDATE else f"{t['value']:.4g}"
        lim_rows.append([f"{k}: {desc}", t["unit"], val, f"{word} {t['recommended']:.4g}",
                         f"{word} {t['exceptional']:.4g}",
                         t["band"], "per candidate" if k in _PER_CANDIDATE else t["tier"], t["clause"], t["status"],
                         t["source"]])
    keys = list(ref)
    tier_rows = []
    for r in rows:
        if "tiers" not in r:
            tier_rows.append([r["candidate"]] + ["" for _ in keys] + [r.get("status", "error")])
            continue
        parts = [(f"{r['candidate']} ({tr})", r[f"tiers_{tr}"]) for tr in ("entry", "exit") if f"tiers_{tr}" in r] \
            or [(r["candidate"], r["tiers"])]
        for label, tiers in parts:
            cells = [label]
            for k in keys:
                t = tiers[k]
                cells.append(f"{t['value']:.4g} {t['tier']}" + (" ✗" if t["tier"] == "fail" else ""))
            fail = any(t["tier"] == "fail" for t in tiers.values())
            exc = any(t["tier"] == "exceptional" for t in tiers.values())
            tier_rows.append(cells + ["fail" if fail else ("exceptional" if exc else "pass")])
    head = ["candidate"] + [f"{k} [{ref[k]['unit']}]" for k in keys] + ["verdict"]
    return [(f"Limit profile {profile.name}: {profile.title}",
             ["quantity", "unit", "value", "recommended", "exceptional", "speed band", "tier", "clause", "status",
              "source"], lim_rows),
            (f"Limit tiers per candidate ({profile.name}; a fail blocks pass, exceptional is allowed)", head,
             tier_rows)]


def _md_block(head: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + ["| " + " | ".join(r) + " |" for r in rows]


def _figures(out: Path, dc: DesignCfg, rows, sims, ev) -> dict:
    """PNG figures along the simulated route (the whole curve with layout:
    whole) for the `top` candidates: plan (the best one, by element),
    curvature, cant, cant deficiency at the line speed (and the cant excess at
    v_min), felt lateral acceleration of the body, max Y/Q."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tcsim.alignment import pose

    top = [r for r in rows if r["rank"] != "" and r["candidate"] in sims][: dc.top]
    figdir = out / "figures"
    figdir.mkdir(exist_ok=True)
    files = {}
    if not top:
        return files
    route0 = ev.full_route(sims[top[0]["candidate"]][0])
    s = np.linspace(0.0, route0.length, 2001)
    specs = [("plan", "y [m] (lateral offset from the first straight)"), ("curvature", "curvature k [1/km]"),
             ("cant", "cant D [mm]"), ("cant_deficiency", "cant deficiency I at v, excess E at v_min (dotted) [mm]"),
             ("acceleration", "felt lateral acceleration of the body [m/s²]"), ("yq", "max Y/Q of the wheels [-]")]
    for key, ylabel in specs:
        fig, ax = plt.subplots(figsize=(8, 4.2))
        if key == "plan":
            for el in route0.elements():
                ss = np.linspace(el.s0, el.s1, max(2, int(el.length) + 1))
                x, y, _ = pose(route0, ss)
                ax.plot(x, y, lw=2, label=f"{el.name} ({el.kind}, {el.length:.1f} m)")
            ax.set_xlabel(f"x [m] (plan of {top[0]['candidate']}; start at the origin, heading +x)")
        for r in ([] if key == "plan" else top):
            shape, res = sims[r["candidate"]]
            route = ev.full_route(shape)
            lab = f"{r['rank']}. {r['candidate']}"
            if key == "curvature":
                ax.plot(s, np.abs(route.curvature(s)) * 1e3, label=lab)
            elif key == "cant":
                ax.plot(s, route.superelevation(s) * 1e3, label=lab)
            elif key == "cant_deficiency":
                k, h = np.abs(route.curvature(s)), route.superelevation(s)
                line = ax.plot(s, (dc.s_rail * dc.v**2 * k / GRAVITY - h) * 1e3, label=lab)[0]
                ax.plot(s, (h - dc.s_rail * dc.v_min**2 * k / GRAVITY) * 1e3, ls=":", color=line.get_color())
            elif key == "acceleration":
                ax.plot(res.s, res.histories["a_felt"], lw=0.8, label=lab)
            elif "YQ" in res.histories:
                ax.plot(res.s, np.max(np.abs(res.histories["YQ"]), axis=1), lw=0.8, label=lab)
        if key != "plan":
            for x in route0.breakpoints:
                ax.axvline(x, color="0.6", lw=0.8, ls="--")
            ax.set_xlabel("car body position s along the route [m] (dashed: transition starts and ends)")
        if key == "yq":
            ax.axhline(dc.limits.yq, color="r", lw=0.8, ls=":", label=f"limit {dc.limits.yq:g}")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        p = figdir / f"{key}.png"
        fig.savefig(p, dpi=100)
        plt.close(fig)
        files[f"figures/{key}.png"] = p
    return files


def _html(dc: DesignCfg, qf, intro, tables, head, body, figs, files, notes) -> str:
    """index.html: the report's page template (pipeline.report.html) over the design's Sections."""
    from pipeline.report.html import page, render, render_notes
    from pipeline.studies.section import Figure, Notes, Section, Table

    title = f"tcsim design: R = {dc.R:g} m, H = {dc.H * 1e3:g} mm, v = {dc.v:g} m/s"
    secs = [Section(heading).add(Table(tuple(th), tuple(tuple(r) for r in tr))) for heading, th, tr in tables]
    secs.append(Section(f"Candidates ranked by {qf}",
                        "✗: beyond the limit of conf/design.yaml; n/a: not available from the model. design.csv "
                        "holds every column (each rule's minimum length, limits, pass/fail, coefficients, reasons). "
                        "pass also needs no fail in the limit profile (an exceptional tier is allowed and named)."
                        ).add(Table(tuple(head), tuple(tuple(r) for r in body))))
    if notes:
        secs.append(Section("Notes").add(Notes(tuple(notes))))
    figures = Section("Figures")
    for name in figs:
        figures.add(Figure(name, Path(name).stem.replace("_", " ")))
    secs.append(figures)
    secs.append(Section("Files", files=tuple(n for n in ("design.csv", "design.md", "alignment.ifc", "alignment.xml",
                                                          "stations.csv", "critical_speeds.csv", "config.yaml")
                                             if n in files)))
    return page(title, render_notes(intro) + "".join(render(sec) for sec in secs))


