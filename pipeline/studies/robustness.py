"""Rankings that survive the model's uncertainty: `tcsim robustness results/<experiment>`.

The vehicle is assumed (tcsim/params/vehicle/hsfv1.yaml) and several modelling
choices are open (spin model, tread contact, kink reading); the QF moves
with them by more than many of the differences Table 4 ranks.
For every route of an experiment folder this re-simulates (QF only) every
curve of the batch - the route's initial curve, the 3rd-degree parabola and
every stored optimum (pipeline.engine.store.read_table(root, "optimum")) - under a
named set of model variants (conf/robustness/default.yaml: each an override
list of the conf tree, applied on top of the route's stored job config),
ranks the curves per route and variant by the experiment's QF reading
(model.qf, under the variant's solver.kinks) and reports whether the winner
(rank 1) is the same curve under every variant.

Outputs (RESULTS_DIR/report/):

* robustness.parquet / robustness.csv, tidy, one row per (route, curve,
  variant): route, number, curve, label, variant, reading ("<qf>/<kinks>"),
  qf [m/s^2], rank (1 = lowest qf of the route under that variant, among
  the curves whose simulation is "ok"; ties share the lower rank), status,
  reason, qf_over_baseline_initial (qf / qf of the route's initial curve
  under the baseline variant [-]);
* robustness.md: per route the winner under each variant, the "same winner"
  flag and the table;
* robustness.png: per route, each curve's qf under each variant normalised
  by the baseline initial curve;
* `robustness_section(df)` returns the table as a Section (pipeline.studies.section) of the
  report (pipeline.report.build calls it when robustness.parquet exists).

Exit status: 0 done (failed simulations are rows with their status), 2 bad
arguments, a bad variant (named in the message) or no such folder.
"""
from __future__ import annotations

import argparse
import copy
import functools
import json
import math
import os
import sys
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from pipeline.studies.common import route_configs
from pipeline.studies.section import Figure, Notes, Section, Table

__all__ = ["VariantError", "COLUMNS", "REFUSED_KEYS", "load_variants", "check_variants", "apply_overrides",
           "batch_curves", "unique_variants", "robustness_table", "rank_curves", "winners", "markdown", "figure",
           "robustness_section", "main"]

#: columns of robustness.parquet / .csv, in order
COLUMNS = ("route", "number", "curve", "label", "variant", "reading", "qf", "rank", "status", "reason",
           "qf_over_baseline_initial")
#: override keys a variant may not set: they define the batch's curves (route, demand, initial, job,
#: experiment), how it runs (runtime, quick) or the reading it is ranked by (model.kind, model.qf)
REFUSED_KEYS = ("route", "demand", "initial", "job", "experiment", "runtime", "quick", "hydra", "model.kind",
                "model.qf")
#: the default variant set
DEFAULT_VARIANTS = Path(__file__).resolve().parents[2] / "conf" / "robustness" / "default.yaml"
#: the variant every other one is compared with (and the figure's normalisation)
BASELINE = "baseline"


class VariantError(ValueError):
    """A bad variant definition or override (exit status 2); the message names the variant."""


# ----------------------------------------------------------------- variants
def load_variants(path: str | Path | None = None, only: Sequence[str] | None = None) -> dict[str, list[str]]:
    """{variant name: [Hydra override, ...]} from a variants file (default
    conf/robustness/default.yaml, key `variants`), optionally only the
    variants named in `only` (the baseline is always kept first).

    Raises VariantError for a missing file, a missing baseline, a variant
    that is not a list of "key=value" strings or an unknown name in `only`.
    """
    from omegaconf import OmegaConf

    path = Path(path) if path is not None else DEFAULT_VARIANTS
    if not path.is_file():
        raise VariantError(f"no variants file {path}")
    raw = OmegaConf.to_container(OmegaConf.load(path), resolve=True)
    var = raw.get("variants") if isinstance(raw, dict) else None
    if not isinstance(var, dict) or not var:
        raise VariantError(f"{path.name}: expected a mapping `variants: {{name: [override, ...]}}`")
    out = {}
    for name, ovr in var.items():
        if not isinstance(ovr, list) or not all(isinstance(o, str) and "=" in o for o in ovr):
            raise VariantError(f"variant {name!r}: expected a list of 'key=value' overrides, got {ovr!r}")
        out[str(name)] = list(ovr)
    if BASELINE not in out:
        raise VariantError(f"{path.name}: a variant named {BASELINE!r} (usually []) is required; got {list(out)}")
    if only:
        unknown = sorted(set(only) - set(out))
        if unknown:
            raise VariantError(f"unknown variant(s) {unknown}; allowed: {list(out)}")
        out = {k: v for k, v in out.items() if k == BASELINE or k in only}
    return {BASELINE: out[BASELINE], **{k: v for k, v in out.items() if k != BASELINE}}


def _key(override: str) -> str:
    return override.lstrip("+~").split("=", 1)[0].strip()


def _base(cfg: dict | None) -> tuple:
    """The overrides that give the default conf tree the stored config's model kind (its parameters)."""
    from pipeline.engine.schema import MODEL_OPTIONS

    return () if cfg is None else (f"model={MODEL_OPTIONS[cfg['model']['kind']]}",)


def check_variants(variants: dict[str, list[str]], cfg: dict | None = None) -> None:
    """Compose every variant's overrides on the default conf tree (Hydra;
    with the model kind of the stored job config `cfg` if given) and validate
    the result (pipeline.engine.schema.validate); raises VariantError naming the
    variant and the override or key that is wrong."""
    from pipeline.engine.config import build, compose
    from pipeline.engine.schema import schema_class, validate

    for name, ovr in variants.items():
        for o in ovr:
            k = _key(o)
            if any(k == r or k.startswith(r + ".") for r in REFUSED_KEYS):
                raise VariantError(f"variant {name!r}: override {o!r} sets {k}, which a variant may not change "
                                   f"(refused: {', '.join(REFUSED_KEYS)}); allowed: vehicle.*, track.*, "
                                   f"contact.*, solver.*, model.<surrogate parameter>, vehicle=<file>")
        try:
            composed = compose(["job.task=simulate", *_base(cfg), *ovr])
        except Exception as e:  # noqa: BLE001 -- Hydra's override and composition errors
            raise VariantError(f"variant {name!r}: overrides {ovr} do not compose: {type(e).__name__}: {e}") \
                from None
        try:
            validate(composed)
            for g in ("vehicle", "track", "contact", "solver"):   # checked even where a surrogate ignores them
                build(composed[g], schema_class(g), where=g)
        except ValueError as e:
            raise VariantError(f"variant {name!r}: overrides {ovr} give an invalid config: {e}") from None


def apply_overrides(cfg: dict, overrides: Sequence[str]) -> dict:
    """A copy of the resolved job config `cfg` with Hydra `overrides` applied.

    The overrides are composed on the default conf tree with cfg's model
    kind (so Hydra parses and types the values and resolves group options); each override's key then
    takes the composed value: a leaf (vehicle.suspension.c_y=3e4) is set, a
    group (vehicle=hsfv1_literal) replaced whole; ~key deletes it. A group option that selects another group's
    set (vehicle=cooperrider: solver set ros34pw2_stiff, `selected_leaves`) also sets the leaves in which that selection
    changes the default tree, where cfg still has the default tree's value (so the run's solver.kinks and any
    tolerance it set itself stay); the variant's own keys come after.
    """
    out = copy.deepcopy(cfg)
    if not overrides:
        return out
    composed = _composed(tuple(overrides), _base(cfg))
    for o in overrides:
        for path, (default, value) in selected_leaves(o, _base(cfg)).items():
            node = out
            for p in path[:-1]:
                node = node.setdefault(p, {})
            if node.get(path[-1]) == default:
                node[path[-1]] = copy.deepcopy(value)
    for o in overrides:
        path = _key(o).split(".")
        node, src = out, composed
        for p in path[:-1]:
            node = node.setdefault(p, {})
            src = src.get(p, {}) if isinstance(src, dict) else {}
        if o.startswith("~"):
            node.pop(path[-1], None)
        else:
            node[path[-1]] = copy.deepcopy(src[path[-1]])
    return out


def selected_leaves(override: str, base: tuple = ()) -> dict[tuple, tuple]:
    """{leaf path: (default tree's value, value under the override)} of the leaves outside the override's own
    group that a group selection changes (vehicle=cooperrider, which selects solver set ros34pw2_stiff: the solver's
    tolerances); {} for a key=value override or a selection that changes only its own group."""
    key = _key(override)
    if override.startswith("~") or "=" not in override or "." in key:
        return {}

    def leaves(d: dict, pre: tuple = ()) -> dict:
        out = {}
        for k, v in d.items():
            out.update(leaves(v, pre + (k,)) if isinstance(v, dict) and v else {pre + (k,): v})
        return out

    a, b = (leaves({k: v for k, v in _composed(o, base).items() if k not in (key, "job", "hydra")})
            for o in ((), (override,)))
    return {k: (a[k], v) for k, v in b.items() if k in a and a[k] != v}


@functools.lru_cache(maxsize=64)
def _composed(overrides: tuple, base: tuple) -> dict:
    """The default conf tree composed with `base` and `overrides`, resolved (cached: apply_overrides copies
    from it)."""
    from omegaconf import OmegaConf

    from pipeline.engine.config import compose

    return OmegaConf.to_container(compose(["job.task=simulate", *base, *overrides]), resolve=True)


# ------------------------------------------------------------------- curves
def batch_curves(root: str | Path) -> list[dict]:
    """Per route of the experiment under root: {"route", "number", "config",
    "curves": [(key, label, shape), ...]} - the route's initial standard
    curve, the 3rd-degree parabola and every stored optimum (A' from the
    optimum table, pipeline.engine.store.coeffs_of)."""
    from tcsim.curves import Parabola3, PolyCurve, standard_curve

    from pipeline.engine.store import coeffs_of, manifest, read_table, without_perturbed

    root = Path(root)
    cfgs = route_configs(manifest(root), lambda c: c["job"].get("task") == "simulate")  # a simulate job if any
    opt = without_perturbed(read_table(root, "optimum"))    # the spread's starts are no more curves
    out = []
    for name, (cfg, number) in sorted(cfgs.items(), key=lambda kv: (str(kv[1][1]), kv[0])):
        r = cfg["route"]
        curves = [("initial", f"initial {r['initial']} (n={r['degree']})", standard_curve(r["degree"], r["initial"])),
                  ("parabola3", "3rd-degree parabola", Parabola3())]
        if not opt.empty:
            rows = opt[opt["route"].astype(str) == name].sort_values(["idz", "initial"])
            for _, row in rows.iterrows():
                coeffs = {p: a for p, a in coeffs_of(row, opt.columns).items() if not math.isnan(a)}
                curves.append((f"optimum-idz{int(row['idz'])}-{row['initial']}",
                               f"optimum IDZ={int(row['idz'])} from {row['initial']}", PolyCurve(coeffs)))
        out.append({"route": name, "number": number, "config": cfg, "curves": curves})
    return out


# -------------------------------------------------------------- simulations
def _effective(cfg: dict, overrides: Sequence[str]) -> dict:
    """The route's job config under a variant, as a plain simulation job."""
    eff = apply_overrides(cfg, overrides)
    eff["job"] = {"task": "simulate", "curve": "initial"}
    return eff


def _signature(cfg: dict) -> str:
    """What decides a simulation's QF: every group but the job's bookkeeping."""
    return json.dumps({k: v for k, v in cfg.items() if k not in ("job", "runtime", "hydra", "experiment")},
                      sort_keys=True, default=str)


def _simulate_variant(routes: list[dict], variant: str, overrides: list[str]) -> list[dict]:
    """Rows (without rank) of every curve of every route under one variant (runs in a joblib worker)."""
    import warnings

    from tcsim.quality import reading_name

    from pipeline.engine.model import Model
    from pipeline.engine.schema import validate

    rows = []
    for r in routes:
        base = {"route": r["route"], "number": r["number"], "variant": variant}
        try:
            eff = _effective(r["config"], overrides)
            jc = validate(eff)
            model, q = Model(jc), jc.model.qf
            reading = reading_name(q, jc.params["solver"].kinks) if jc.model.kind == "vehicle" else q
        except Exception as e:  # noqa: BLE001 -- the route's rows carry the reason
            rows += [{**base, "curve": k, "label": lb, "reading": "", "qf": math.nan, "status": "error",
                      "reason": f"config: {type(e).__name__}: {e}"} for k, lb, _ in r["curves"]]
            continue
        for key, label, shape in r["curves"]:
            row = {**base, "curve": key, "label": label, "reading": reading}
            try:
                with np.errstate(all="ignore"), warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    res = model.simulate(shape, outputs="qf")
                ok = res.status == "ok"
                row.update(qf=float(res.qf.get(q, math.nan)) if ok else math.nan, status=res.status,
                           reason="" if ok else str(res.reason))
            except Exception as e:  # noqa: BLE001 -- a failed simulation is a row with its status
                row.update(qf=math.nan, status="error", reason=f"{type(e).__name__}: {e}")
            rows.append(row)
    return rows


def unique_variants(routes: list[dict], variants: dict[str, list[str]]) -> dict[str, list[str]]:
    """{simulated variant: [variant names it stands for]}: variants whose config equals another's on
    every route are simulated once."""
    groups: dict[str, list[str]] = {}
    sig_of: dict[tuple, str] = {}
    for name, ovr in variants.items():
        try:
            sig = tuple(_signature(_effective(r["config"], ovr)) for r in routes)
        except Exception:  # noqa: BLE001 -- simulated on its own; the worker records the error
            sig = (name,)
        if sig in sig_of:
            groups[sig_of[sig]].append(name)
        else:
            sig_of[sig] = name
            groups[name] = [name]
    return groups


def rank_curves(df: pd.DataFrame) -> pd.DataFrame:
    """df with `rank` (1 = lowest qf per route and variant among the "ok"
    rows; ties share the lower rank, method "min") and
    qf_over_baseline_initial (qf / qf of the route's initial curve under the
    baseline variant)."""
    df = df.copy()
    ok = (df["status"] == "ok") & np.isfinite(df["qf"].astype(float))
    df["rank"] = df["qf"].where(ok).groupby([df["route"], df["variant"]]).rank(method="min").astype("Int64")
    ref = df[(df["variant"] == BASELINE) & (df["curve"] == "initial") & ok].set_index("route")["qf"]
    df["qf_over_baseline_initial"] = df["qf"] / df["route"].map(ref)
    return df


#: simulations that cost about as much as starting a joblib worker (a fresh process: its imports and
#: numba's cache load, 3-5 s, against ~40 ms a route simulation; measured on 2 cores)
SIMS_PER_WORKER = 100


def workers(n_jobs: int, n_tasks: int, n_sims: int) -> int:
    """How many processes simulate `n_tasks` tasks of `n_sims` simulations in all: at most n_jobs (-1:
    every core) and n_tasks, and 1 (this process, whose kernels are loaded) unless each worker gets
    SIMS_PER_WORKER simulations or more. The rows are the same either way."""
    cores = n_jobs if n_jobs > 0 else (os.cpu_count() or 1)
    return max(1, min(cores, n_tasks, n_sims // SIMS_PER_WORKER))


def robustness_table(routes: list[dict], variants: dict[str, list[str]], *, n_jobs: int = 1,
                     progress: bool = False) -> pd.DataFrame:
    """The tidy table (COLUMNS) of every curve of `routes` (batch_curves) under
    every variant; joblib over the distinct variants (n_jobs workers, -1 all
    cores; fewer where the work is small, `workers`), a tqdm bar with progress."""
    groups = unique_variants(routes, variants)
    todo = list(groups)
    n = workers(n_jobs, len(todo), len(todo) * sum(len(r["curves"]) for r in routes))
    if n == 1:
        it = (_simulate_variant(routes, v, variants[v]) for v in todo)
    else:
        from joblib import Parallel, delayed

        it = Parallel(n_jobs=n, return_as="generator")(
            delayed(_simulate_variant)(routes, v, variants[v]) for v in todo)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, total=len(todo), desc="robustness: variants", unit="variant")
    rows = []
    for v, got in zip(todo, it):
        for name in groups[v]:
            rows += [{**r, "variant": name} for r in got]
    df = pd.DataFrame(rows, columns=[c for c in COLUMNS if c not in ("rank", "qf_over_baseline_initial")])
    order = {n: i for i, n in enumerate(variants)}
    df = df.sort_values(["route", "variant"], key=lambda s: s.map(order) if s.name == "variant" else s,
                        kind="stable").reset_index(drop=True)
    return rank_curves(df)[list(COLUMNS)]


# ------------------------------------------------------------------ summary
def winners(df: pd.DataFrame) -> pd.DataFrame:
    """One row per route: winner_<variant> (the curve of rank 1; ties joined
    by " = "; "" when no curve ran), same_winner (the same single curve wins
    under every variant and no curve of the route failed in any), n_failed,
    and margin_pct (the smallest gap, over the variants, between the winner
    and the runner-up, 100 (qf_2 - qf_1) / qf_1 [%])."""
    variants = list(dict.fromkeys(df["variant"]))
    out = []
    for route, g in df.groupby("route", sort=False):
        row = {"route": route, "number": g["number"].iloc[0]}
        wins, margins = [], []
        for v in variants:
            gv = g[g["variant"] == v]
            w = gv[gv["rank"] == 1]["curve"].tolist()
            row[f"winner_{v}"] = " = ".join(w)
            wins.append(tuple(w))
            q = np.sort(gv.loc[gv["rank"].notna(), "qf"].to_numpy(dtype=float))
            if len(q) >= 2 and q[0] > 0:
                margins.append(100.0 * (q[1] - q[0]) / q[0])
        n_failed = int((g["status"] != "ok").sum())
        row["same_winner"] = bool(n_failed == 0 and all(len(w) == 1 for w in wins) and len(set(wins)) == 1)
        row["n_failed"] = n_failed
        row["margin_pct"] = min(margins) if margins else math.nan
        out.append(row)
    return pd.DataFrame(out)


def _label_of(df: pd.DataFrame) -> dict:
    return dict(zip(zip(df["route"], df["curve"]), df["label"]))


def _sentences(df: pd.DataFrame, win: pd.DataFrame) -> list[str]:
    """What the table says: per route the winners, and over all routes how many keep theirs."""
    labels = _label_of(df)
    variants = list(dict.fromkeys(df["variant"]))
    out = []
    for _, w in win.iterrows():
        by = {}
        for v in variants:
            by.setdefault(w[f"winner_{v}"], []).append(v)
        text = "; ".join(f"{' = '.join(labels.get((w['route'], c), c) for c in k.split(' = ')) if k else 'none'}"
                         f" under {', '.join(vs)}" for k, vs in by.items())
        flag = "same winner under every variant" if w["same_winner"] else "the winner CHANGES"
        out.append(f"Route {w['number']}: {flag} ({text}); smallest winner margin "
                   f"{w['margin_pct']:.2f} %" + (f"; {w['n_failed']} failed simulation(s)" if w["n_failed"] else "")
                   + ".")
    n = int(win["same_winner"].sum())
    out.insert(0, f"The winner is the same under all {len(variants)} variants on {n} of {len(win)} routes.")
    return out


def markdown(df: pd.DataFrame) -> str:
    """robustness.md: the sentences of the summary and one table per route (qf under each variant)."""
    if df.empty:
        return "# Robustness of the ranking\n\nNo curves in this experiment.\n"
    win = winners(df)
    variants = list(dict.fromkeys(df["variant"]))
    lines = ["# Robustness of the ranking under model variants", "",
             f"Reading: {', '.join(sorted(set(df['reading'].astype(str)) - {''}))}; qf [m/s²] per curve and "
             "variant, (rank) 1 = lowest on the route, bold: the winner.", ""]
    lines += [f"- {s}" for s in _sentences(df, win)] + [""]
    for route, g in df.groupby("route", sort=False):
        lines += [f"## Route {g['number'].iloc[0]}", "", "| curve | " + " | ".join(variants) + " |",
                  "|---|" + "---|" * len(variants)]
        for curve, gc in g.groupby("curve", sort=False):
            cells = []
            for v in variants:
                r = gc[gc["variant"] == v].iloc[0]
                if r["status"] != "ok":
                    cells.append(f"{r['status']}")
                    continue
                t = f"{r['qf']:.5f} ({int(r['rank'])})"
                cells.append(f"**{t}**" if r["rank"] == 1 else t)
            lines.append(f"| {gc['label'].iloc[0]} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def figure(df: pd.DataFrame, path: str | Path) -> None:
    """robustness.png: per route, grouped bars of each curve's qf under each
    variant divided by the baseline initial curve's qf."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    routes = list(dict.fromkeys(df["route"]))
    if not routes:
        return
    variants = list(dict.fromkeys(df["variant"]))
    ncol = min(2, len(routes))
    nrow = int(math.ceil(len(routes) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(7.0 * ncol, 3.4 * nrow), squeeze=False)
    width = 0.8 / len(variants)
    colours = plt.get_cmap("tab10" if len(variants) <= 10 else "tab20")
    n_col = 10 if len(variants) <= 10 else 20
    for ax, name in zip(axes.ravel(), routes):
        g = df[df["route"] == name]
        curves = list(dict.fromkeys(g["curve"]))
        x = np.arange(len(curves))
        for i, v in enumerate(variants):
            gv = g[g["variant"] == v].set_index("curve")
            y = [float(gv.loc[c, "qf_over_baseline_initial"]) if c in gv.index else math.nan for c in curves]
            ax.bar(x - 0.4 + (i + 0.5) * width, y, width, label=v, color=colours(i % n_col))
        ax.axhline(1.0, color="k", lw=0.6)
        labels = _label_of(g)
        ax.set_xticks(x)
        ax.set_xticklabels([labels[(name, c)].replace("optimum ", "opt. ").replace("3rd-degree parabola", "parabola")
                            .replace(" from ", "\n") for c in curves], fontsize=7)
        ax.set_title(f"Route {g['number'].iloc[0]}: " + ", ".join(sorted(set(g["reading"].astype(str)) - {""})),
                     fontsize=9)
        ax.set_ylabel("QF / QF(initial, baseline) [-]", fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    for ax in axes.ravel()[len(routes):]:
        ax.axis("off")
    axes.ravel()[0].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def robustness_section(df: pd.DataFrame) -> Section:
    """The report's section (pipeline.studies.section): the summary sentences, the winners per route and
    variant, the figure (robustness.png beside index.html) and the full table."""
    if df.empty:
        return Section("Robustness of the ranking", "robustness.parquet holds no rows.")
    win = winners(df)
    variants = list(dict.fromkeys(df["variant"]))
    labels = _label_of(df)
    sec = Section("Robustness of the ranking under model variants",
                  "Every curve of the batch re-simulated under each model variant of conf/robustness/default.yaml "
                  "(docs/robustness.md) and ranked per route by the experiment's QF reading.",
                  files=("robustness.csv", "robustness.md"), command="tcsim robustness", key="robustness")
    sec.add(Notes(tuple(_sentences(df, win))))
    rows, marks = [], []
    for _, w in win.iterrows():
        cells = [str(w["number"]), "yes" if w["same_winner"] else "NO", f"{w['margin_pct']:.2f}"]
        cells += [" = ".join(labels.get((w["route"], c), c) for c in w[f"winner_{v}"].split(" = ") if c)
                  for v in variants]
        rows.append(tuple(cells))
        marks.append("" if w["same_winner"] else "warn")
    sec.add(Table(("route", "same winner", "smallest margin [%]", *variants), tuple(rows), tuple(marks)))
    sec.add(Figure("robustness.png", "QF of each curve under each variant, divided by the QF of the route's "
                   "initial curve under the baseline."))
    every = tuple((str(r["number"]), r["label"], r["variant"], r["reading"], "" if math.isnan(r["qf"]) else f"{r['qf']:.5f}",
                   "" if pd.isna(r["rank"]) else str(int(r["rank"])),
                   "" if pd.isna(r["qf_over_baseline_initial"]) else f"{r['qf_over_baseline_initial']:.3f}",
                   r["status"] if r["status"] == "ok" else f"{r['status']}: {r['reason']}") for _, r in df.iterrows())
    return sec.add(Table(("route", "curve", "variant", "reading", "QF [m/s²]", "rank", "QF / QF(initial, baseline)",
                          "status"), every, folded=f"Every curve and variant ({len(df)} rows)"))


# ---------------------------------------------------------------------- CLI
def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="tcsim robustness",
        description="Re-simulate every curve of an experiment (each route's initial curve, the 3rd-degree "
                    "parabola, every stored optimum) under a set of model variants and report whether the "
                    "best curve of each route stays the best under all of them (docs/robustness.md).",
        epilog="Writes robustness.parquet, robustness.csv, robustness.md and robustness.png into "
               "RESULTS_DIR/report/ and prints the summary. Exit status: 0 done (failed simulations are rows "
               "with their status), 2 bad arguments, a bad variant or no such folder.")
    ap.add_argument("results_dir", help="an experiment folder, e.g. results/paper or results/quick")
    ap.add_argument("--variants", metavar="FILE", help="variants file (default conf/robustness/default.yaml)")
    ap.add_argument("--only", metavar="NAME", action="append", default=[],
                    help="run only these variants (repeatable; the baseline always runs)")
    ap.add_argument("--n-jobs", type=int, default=None, help="joblib workers (default runtime.n_jobs of conf)")
    ap.add_argument("--quiet", action="store_true", help="print nothing but errors")
    return ap


def write(root: str | Path, variants_file: str | Path | None = None, only: Sequence[str] = (),
          n_jobs: int | None = None, progress: bool = False) -> pd.DataFrame:
    """Rank the folder's curves under the variants and write robustness.parquet / .csv / .md / .png
    under root/report; VariantError for a missing folder, no jobs or a bad variant."""
    root = Path(root)
    if not root.is_dir():
        raise VariantError(f"no results folder {root}")
    variants = load_variants(variants_file, list(only))
    routes = batch_curves(root)
    if not routes:
        raise VariantError(f"{root} holds no jobs (experiment.json or stored simulations)")
    check_variants(variants, routes[0]["config"])
    if n_jobs is None:
        from pipeline.engine.config import compose

        n_jobs = int(compose([]).runtime.n_jobs)
    df = robustness_table(routes, variants, n_jobs=n_jobs, progress=progress)
    out = root / "report"
    out.mkdir(parents=True, exist_ok=True)
    df.to_parquet(out / "robustness.parquet", index=False)
    df.to_csv(out / "robustness.csv", index=False)
    (out / "robustness.md").write_text(markdown(df))
    figure(df, out / "robustness.png")
    return df


def stored_section(out: str | Path) -> Section | None:
    """The report's section from robustness.parquet under out (None where the study has not run)."""
    p = Path(out) / "robustness.parquet"
    return robustness_section(pd.read_parquet(p)) if p.exists() else None


def stage(root: str | Path, overrides: Sequence[str] = ()) -> Section | None:
    """The batch's stage: its curves under conf/robustness/default.yaml into root/report; its Section."""
    write(root)
    return stored_section(Path(root) / "report")


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        df = write(args.results_dir, args.variants, args.only, args.n_jobs, progress=not args.quiet)
    except VariantError as e:
        print(f"pipeline.robustness: {e}", file=sys.stderr)
        return 2
    if not args.quiet:
        out = Path(args.results_dir) / "report"
        print("\n".join(x for x in markdown(df).splitlines() if x.startswith("- ")))
        print(f"wrote {out / 'robustness.parquet'}, robustness.csv, robustness.md, robustness.png")
    return 0


if __name__ == "__main__":
    # through the package module, so that joblib's workers unpickle pipeline.studies.robustness's functions, not __main__'s
    from pipeline.studies import robustness as _this

    raise SystemExit(_this.main())
