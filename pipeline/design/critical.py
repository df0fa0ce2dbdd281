"""The linear critical speed of each vehicle a design simulates, and whether the design speed lies above it.

A design (pipeline.design.tool) simulates its candidates with the design's
vehicle and re-simulates the best of them under every variant of the
uncertainty set (pipeline.studies.recommend.uncertainty_variants), some of
which change the vehicle (its damping, its spin model, the calibrated car, the
bogie car). Above its linear critical speed a vehicle hunts on straight track,
and its QF ranks curves by how they excite a hunting vehicle. So every
variant's vehicle gets its linear critical speed on the design's own
wheel/rail pair and track (`critical_speeds`), and a variant whose vehicle runs
above it at the design speed is flagged in the design's notes, tables and
run.json.

The linear critical speed is that of `tcsim modal --sweep FROM:TO:STEP`
(tcsim.modal.stability_sweep): the lowest speed of the grid GRID_FROM,
GRID_FROM + GRID_STEP, ... at which a lateral mode up to F_MAX has a positive
real part, refined by bisection to TOL from the grid point below; inf where
no grid speed up to the grid's top is unstable. The grid is walked upwards
and stops at its first unstable speed, so the result equals the sweep's on the
same grid at a fraction of its cost. The grid's top is V_TOP, or 1.25 times
the design speed where that is higher.

Each result is cached per vehicle, track, wheel/rail pair, the solver's
contact settings (tread_contact, contact_smoothing) and grid, in memory and
as a JSON file under <results_dir>/cache/critical_speed/ (its name a hash of
that key and of the model's source files, so a changed model computes anew).
"""
from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

__all__ = ["GRID_FROM", "GRID_STEP", "V_TOP", "TOL", "F_MAX", "STATS", "linear_critical_speed", "critical_speeds",
           "clear_memory", "flag_lines", "table", "as_json", "write_csv"]

GRID_FROM = 5.0     # [m/s] first speed of the grid (that of `tcsim modal --sweep 5:60:1`)
GRID_STEP = 1.0     # [m/s] grid step (idem)
V_TOP = 60.0        # [m/s] the grid's top (that of `tcsim modal --sweep 5:60:1`; 1.25 times the design speed
                    # where that is higher)
TOL = 0.05          # [m/s] bisection tolerance (tcsim.modal.stability_sweep's)
F_MAX = 20.0        # [Hz] highest lateral mode considered (idem)

_MEMORY: dict[str, float] = {}
#: how many critical speeds this process computed (not read from a cache)
STATS = {"computed": 0}


def clear_memory() -> None:
    """Forget the critical speeds cached in memory (the files stay)."""
    _MEMORY.clear()


def _source_stamp() -> str:
    """sha256 of the model's source files (the simulation's, as pipeline.engine.hashing reads them, and the
    linearisation's)."""
    from pipeline.engine.hashing import SOURCE_ROOT, code_hash

    h = hashlib.sha256(code_hash({"model": {"kind": "vehicle"}, "job": {"task": "simulate"}}).encode())
    for name in ("modal.py", "stability.py"):
        h.update((SOURCE_ROOT / "tcsim" / name).read_bytes())
    return h.hexdigest()[:16]


def _key(system, v_top: float) -> str:
    contact = getattr(system.contact, "params", system.contact)
    sol = system.solver
    text = json.dumps({"vehicle": repr(system.vehicle), "track": repr(system.track), "contact": repr(contact),
                       "tread_contact": sol.tread_contact, "contact_smoothing": sol.contact_smoothing,
                       "grid": [GRID_FROM, GRID_STEP, v_top, TOL, F_MAX]}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _unstable(system, v: float) -> bool:
    """Whether a lateral mode up to F_MAX of the model linearised at v [m/s] grows: tcsim.modal.stability_sweep's
    criterion (the eigenvalues of tcsim.modal.linearise, each pair once, frequency up to F_MAX, kinetic-energy share
    of the lateral DOFs > 0.5 as tcsim.modal.modes weighs it; the largest real part > 0), on the arrays at once."""
    import numpy as np

    from tcsim.modal import dof_masses, linearise
    from tcsim.state import layout_of

    A, _, idx = linearise(system, float(v))
    lam, vec = np.linalg.eig(A)
    n = idx.size
    lay = layout_of(system.vehicle)
    e = dof_masses(system.vehicle, system.track)[idx][:, None] * np.abs(vec[:n, :]) ** 2
    tot = e.sum(axis=0)
    lat = np.array([i in lay.lateral for i in idx])
    share = np.where(tot > 0, e[lat].sum(axis=0) / np.where(tot > 0, tot, 1.0), 0.0)
    f = np.abs(lam.imag) / (2 * math.pi)
    keep = (lam.imag >= 0.0) & (f <= F_MAX) & (share > 0.5)
    if not np.any(keep & (f > 0)):
        raise ValueError(f"no oscillatory lateral mode up to {F_MAX:g} Hz at {v:g} m/s")
    return bool(np.max(lam.real[keep]) > 0)


def _compute(system, v_top: float) -> float:
    from tcsim.stability import bisect

    n = int(math.floor((v_top - GRID_FROM) / GRID_STEP + 1e-9)) + 1
    prev = None
    for i in range(n):
        v = GRID_FROM + i * GRID_STEP
        if _unstable(system, v):
            return v if prev is None else bisect(lambda s: _unstable(system, s), prev, v, TOL)[1]
        prev = v
    return math.inf


def linear_critical_speed(system, v_top: float = V_TOP, cache_dir: str | Path | None = None) -> float:
    """The linear critical speed [m/s] of `system`'s vehicle on straight track (module docstring), inf where it
    is stable on the whole grid up to v_top [m/s]; cached in memory and, with cache_dir, on disk."""
    if not (isinstance(v_top, (int, float)) and math.isfinite(v_top) and v_top >= GRID_FROM):
        raise ValueError(f"v_top must be a speed >= {GRID_FROM:g} m/s; got {v_top!r}")
    key = f"{_key(system, float(v_top))}-{_source_stamp()}"
    if key in _MEMORY:
        return _MEMORY[key]
    path = None if cache_dir is None else Path(cache_dir) / "critical_speed" / f"{key}.json"
    if path is not None and path.is_file():
        try:
            vc = float(json.loads(path.read_text())["v_crit_linear"])
            _MEMORY[key] = vc
            return vc
        except (ValueError, KeyError, TypeError):
            pass                                        # a damaged file: computed and written again
    vc = _compute(system, float(v_top))
    STATS["computed"] += 1
    _MEMORY[key] = vc
    if path is not None:
        from pipeline.engine.store import atomic_write_text

        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, json.dumps({"v_crit_linear": vc if math.isfinite(vc) else "inf",
                                            "vehicle": system.vehicle.name, "v_top": float(v_top)}) + "\n")
    return vc


def critical_speeds(plain: dict, v: float, variants: dict[str, list[str]] | None = None,
                    cache_dir: str | Path | None = None) -> list[dict]:
    """One row per variant (default: the design's own model, `physical`, then every variant of
    pipeline.studies.recommend.uncertainty_variants but the paper's reading, whose vehicle is the design's):
    {variant, vehicle, contact, v_crit [m/s] (inf: stable to v_top), v_top, v [m/s], above (v > v_crit),
    margin_pct (100 (v_crit - v) / v_crit)}. `plain`: the design's resolved config; each variant's system is
    built as the recommendation builds it (pipeline.studies.robustness.apply_overrides)."""
    from omegaconf import OmegaConf

    from pipeline.engine.config import build_system
    from pipeline.studies.recommend import PAPER_READING, uncertainty_variants
    from pipeline.studies.robustness import apply_overrides

    if variants is None:
        variants = {k: o for k, o in uncertainty_variants().items() if k != PAPER_READING}
    v_top = max(V_TOP, math.ceil(1.25 * float(v)))
    rows = []
    for name, ovr in variants.items():
        system = build_system(OmegaConf.create(apply_overrides(plain, ovr)))
        vc = linear_critical_speed(system, v_top, cache_dir)
        cp = getattr(system.contact, "params", None)
        rows.append({"variant": name, "vehicle": system.vehicle.name,
                     "contact": f"{cp.wheel}/{cp.rail}" if hasattr(cp, "wheel") and hasattr(cp, "rail") else "",
                     "v_crit": vc, "v_top": float(v_top), "v": float(v), "above": bool(float(v) > vc),
                     "margin_pct": 100.0 * (vc - float(v)) / vc if math.isfinite(vc) else math.inf})
    return rows


def _speed(r: dict) -> str:
    return f"{r['v_crit']:.2f} m/s" if math.isfinite(r["v_crit"]) else f"none up to {r['v_top']:g} m/s"


def flag_lines(rows: list[dict]) -> list[str]:
    """The design's notes: one sentence per variant whose vehicle runs above its linear critical speed."""
    out = []
    for r in rows:
        if r["above"]:
            who = "the design's own vehicle" if r["variant"] == "physical" else f"variant {r['variant']}"
            out.append(f"{who} ({r['vehicle']}) runs above its linear critical speed at the design speed: "
                       f"{r['v']:g} m/s against {_speed(r)} (linear, straight track, {r['contact'] or 'its own'} "
                       f"wheel/rail pair): it hunts there, so its QF values and ranking are those of a hunting "
                       f"vehicle")
    return out


def table(rows: list[dict]) -> tuple[str, list[str], list[list[str]]]:
    """(heading, header, rows) of the design's table of the variants' linear critical speeds."""
    body = [[r["variant"], r["vehicle"], _speed(r), f"{r['v']:g}",
             "ABOVE ✗" if r["above"] else (f"below ({r['margin_pct']:.0f} % margin)" if math.isfinite(
                 r["margin_pct"]) else "below")] for r in rows]
    return ("Linear critical speed of each variant's vehicle",
            ["variant", "vehicle", "linear critical speed", "design speed [m/s]", "design speed is"], body)


def as_json(rows: list[dict]) -> list[dict[str, Any]]:
    """The rows with inf written as the text "inf" (JSON has no infinity)."""
    return [{k: ("inf" if isinstance(x, float) and math.isinf(x) else x) for k, x in r.items()} for r in rows]


#: units of the columns of critical_speeds.csv
UNITS = {"v_crit": "m/s", "v_top": "m/s", "v": "m/s", "margin_pct": "%"}


def write_csv(rows: list[dict], path: str | Path) -> Path:
    """critical_speeds.csv: one row per variant, the units in the header (written to a temporary name, then
    renamed)."""
    import csv

    path = Path(path)
    cols = list(rows[0]) if rows else ["variant"]
    tmp = path.with_name(f".{path.name}.part")
    with tmp.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow([f"{c} [{UNITS[c]}]" if c in UNITS else c for c in cols])
        for r in as_json(rows):
            w.writerow([r.get(c, "") for c in cols])
    tmp.replace(path)
    return path
