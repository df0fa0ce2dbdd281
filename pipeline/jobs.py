"""Jobs: one composed, validated config each, with an id and a config hash.

`experiment_jobs(overrides)` expands the experiment of the composed config
(conf/experiment/<name>.yaml) into its jobs: per route of experiment.routes,
one optimisation per IDZ of route.idz_runs (if experiment.optimise) and one
full simulation per curve of experiment.baselines. `job_from_config(cfg)`
makes the single job of a composed config (python -m pipeline.run).

The config hash covers exactly what the job's results depend on (the route,
the model and, where used, the vehicle groups, the demand, the initial curve
and the optimiser) plus the tcsim version - never the runtime group, so
changing the number of workers or the results folder re-runs nothing.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from hydra import compose as _hydra_compose
from hydra import initialize_config_dir
from omegaconf import DictConfig, OmegaConf

import tcsim

from .config import CONF_DIR
from .schema import VEHICLE_GROUPS, JobConfig, validate

__all__ = ["Job", "job_from_config", "experiment_jobs", "config_hash", "results_root", "variant", "variant_tag",
           "job_variant", "batch_root"]

#: top-level keys that are not results' content (where and how to run, which batch)
_NOT_CONTENT = ("runtime", "hydra", "experiment", "quick")

#: overrides that the experiment sets per job; a batch refuses them from the user
_JOB_KEYS = ("route", "demand", "job.task", "job.curve", "initial")


@dataclass(frozen=True)
class Job:
    """One unit of work: `cfg` is the resolved config (a plain dict)."""

    id: str
    task: str
    keys: dict          # hive partition keys: route, idz, initial (and curve)
    cfg: dict
    hash: str
    overrides: tuple

    @property
    def jc(self) -> JobConfig:
        return validate(self.cfg)


def _hash_payload(cfg: dict) -> dict:
    task = cfg["job"]["task"]
    keep = ["route", "model", "job"]
    if cfg["model"]["kind"] == "vehicle":
        keep += list(VEHICLE_GROUPS)
    if task == "optimise":
        keep += ["demand", "initial", "optimiser"]
    elif cfg["job"]["curve"] == "initial":
        keep += ["initial"]
    return {"tcsim_version": tcsim.__version__, **{k: cfg.get(k) for k in keep}}


def config_hash(cfg: dict) -> str:
    """sha256 (hex, 16 characters) of what a job's results depend on."""
    text = json.dumps(_hash_payload(cfg), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def job_from_config(cfg: DictConfig | dict, overrides: Sequence[str] = ()) -> Job:
    """The job of one composed config (validated: raises ValueError if bad)."""
    if isinstance(cfg, DictConfig):
        cfg = OmegaConf.to_container(cfg, resolve=True)
    cfg = {k: v for k, v in cfg.items() if k != "hydra"}
    jc = validate(cfg)
    route = jc.route.name
    if jc.job.task == "optimise":
        keys = {"route": route, "idz": jc.demand.idz, "initial": jc.initial.variant}
        jid = f"optimise-{route}-idz{jc.demand.idz}-{jc.initial.variant}"
    else:
        curve = jc.job.curve
        initial = jc.initial.variant if curve == "initial" else "none"
        keys = {"route": route, "idz": 0, "initial": initial, "curve": curve}
        jid = f"simulate-{route}-{curve}" + (f"-{initial}" if curve == "initial" else "")
    return Job(jid, jc.job.task, keys, cfg, config_hash(cfg), tuple(overrides))


def _flat(d: dict, pre: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(_flat(v, f"{pre}{k}."))
        else:
            out[f"{pre}{k}"] = v
    return out


def variant(cfg: dict, reference: dict) -> dict:
    """What `cfg` changes against `reference` in anything a result depends on:
    {dotted key: value of cfg} (runtime, hydra, experiment and quick left out;
    a key cfg lacks is given as None)."""
    def content(c):
        return {k: v for k, v in _flat(c).items() if k.split(".")[0] not in _NOT_CONTENT}
    a, b = content(cfg), content(reference)
    return {k: a.get(k) for k in sorted(set(a) | set(b)) if a.get(k, _MISSING) != b.get(k, _MISSING)}


_MISSING = object()


def variant_tag(diff: dict) -> str:
    """'' for no difference, else 8 hex characters of sha256 over the difference."""
    if not diff:
        return ""
    return hashlib.sha256(json.dumps(diff, sort_keys=True, default=str).encode()).hexdigest()[:8]


def results_root(cfg: dict | DictConfig, diff: dict | None = None) -> Path:
    """results/<experiment name> (results/quick when quick=true), with
    -<variant_tag(diff)> appended when the run changes anything a result
    depends on against the experiment's own configuration (`diff`, from
    `variant`): a variant never writes into the experiment's folder."""
    if isinstance(cfg, DictConfig):
        cfg = OmegaConf.to_container(cfg, resolve=True)
    name = "quick" if cfg.get("quick") else cfg["experiment"]["name"]
    tag = variant_tag(diff or {})
    return Path(cfg["runtime"]["results_dir"]) / (f"{name}-{tag}" if tag else name)


def _reference_overrides(overrides: Sequence[str], keep_job_keys: bool) -> list[str]:
    """The overrides that do not change a result's content: runtime, hydra,
    experiment, quick (and, for one job, the keys that select the job)."""
    out = []
    for o in overrides:
        k = _key(o)
        if k.split(".")[0].split("/")[0] in _NOT_CONTENT or (keep_job_keys and k in _JOB_KEYS):
            out.append(o)
    return out


def _compose_dicts(override_lists):
    """_compose_many, also from inside a running Hydra app (python -m pipeline.run)."""
    from hydra.core.global_hydra import GlobalHydra
    if not GlobalHydra.instance().is_initialized():
        return _compose_many(override_lists)
    out = []
    for ov in override_lists:
        d = OmegaConf.to_container(_hydra_compose(config_name="config", overrides=list(ov)), resolve=True)
        d.pop("hydra", None)
        out.append(d)
    return out


def job_variant(job: Job) -> dict:
    """`variant` of a single job (python -m pipeline.run) against the same job
    selected with no other overrides (route=, demand=, initial=, job.*)."""
    (ref,) = _compose_dicts([_reference_overrides(job.overrides, keep_job_keys=True)])
    return variant(job.cfg, ref)


def batch_root(overrides: Sequence[str] = ()) -> tuple[Path, dict]:
    """(results folder, variant) of the batch `python -m pipeline.all overrides`."""
    (base,) = _compose_dicts([list(overrides)])
    (ref,) = _compose_dicts([_reference_overrides(overrides, keep_job_keys=False)])
    diff = variant(base, ref)
    return results_root(base, diff), diff


def _compose_many(override_lists: Sequence[Sequence[str]]) -> list[dict]:
    out = []
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        for ov in override_lists:
            c = _hydra_compose(config_name="config", overrides=list(ov))
            d = OmegaConf.to_container(c, resolve=True)
            d.pop("hydra", None)
            out.append(d)
    return out


def _key(ov: str) -> str:
    return ov.lstrip("+~").split("=", 1)[0]


def experiment_jobs(overrides: Sequence[str] = ()) -> tuple[dict, list[Job]]:
    """(base config, jobs) of the experiment selected by `overrides`.

    User overrides apply to every job; quick=true adds the experiment's
    quick_overrides (before the user's, which win); experiment.job_overrides
    adds per-job ones (last). Every job is
    composed and validated here, before anything runs (ValueError on a bad
    key, type or combination, naming the job).
    """
    overrides = list(overrides)
    clash = [o for o in overrides if _key(o) in _JOB_KEYS]
    if clash:
        raise ValueError(
            f"a batch sets {list(_JOB_KEYS)} per job; got {clash}. Select routes with "
            f"experiment.routes=[route3,route4] (or run one job with python -m pipeline.run)")
    (base,) = _compose_many([overrides])
    jc = validate(base)
    exp = jc.experiment
    extra = list(exp.quick_overrides) if jc.quick else []
    route_cfgs = _compose_many([overrides + [f"route={r}"] for r in exp.routes])
    plan = []
    for rname, rc in zip(exp.routes, route_cfgs):
        if exp.optimise:
            for idz in rc["route"]["idz_runs"]:
                plan.append([f"route={rname}", f"demand=idz{idz}", "job.task=optimise"])
        for curve in exp.baselines:
            plan.append([f"route={rname}", "job.task=simulate", f"job.curve={curve}"])
    cfgs = _compose_many([extra + overrides + p for p in plan])
    jobs = []
    for p, c in zip(plan, cfgs):
        try:
            job = job_from_config(c, extra + overrides + p)
        except ValueError as e:
            raise ValueError(f"job {' '.join(p)}: {e}") from None
        per_job = exp.job_overrides.get(job.id)
        if per_job:
            ov = extra + overrides + p + list(per_job)
            (c,) = _compose_many([ov])
            job = job_from_config(c, ov)
        jobs.append(job)
    unknown = sorted(set(exp.job_overrides) - {j.id for j in jobs})
    if unknown:
        raise ValueError(f"experiment.job_overrides names no job: {unknown}; jobs are {[j.id for j in jobs]}")
    return base, jobs
