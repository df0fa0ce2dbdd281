"""A vehicle's own solver set in the Hydra tree: vehicle=cooperrider selects solver set ros34pw2_stiff (its
parameter set's defaults entry `override /solver@_global_.solver`), a solver group or solver.<key> on the command
line wins, and an experiment's pinned kink reading stays (docs/vehicles.md, "Solver settings")."""
from __future__ import annotations

import dataclasses

from pipeline.engine.config import build, compose
from pipeline.engine.jobs import experiment_jobs
from tcsim.parameters import parameter_set
from tcsim.system import SolverParams

OWN = parameter_set("solver", "ros34pw2_stiff")
TIGHT = parameter_set("solver", "tight")
DEFAULT = parameter_set("solver", "default")


def _solver(cfg) -> SolverParams:
    return build(cfg.solver, SolverParams)


def test_the_hydra_tree_takes_the_vehicles_solver_set_and_the_command_line_wins():
    assert _solver(compose(["vehicle=cooperrider"])) == OWN
    assert _solver(compose(["solver=ros34pw2", "vehicle=cooperrider"])) == parameter_set("solver", "ros34pw2")
    assert _solver(compose(["vehicle=cooperrider", "solver=tight"])) == TIGHT
    assert _solver(compose(["vehicle=cooperrider", "solver=default"])) == DEFAULT
    assert _solver(compose(["vehicle=cooperrider", "solver.rtol=1e-3"])) == dataclasses.replace(OWN, rtol=1e-3)
    assert _solver(compose(["route=route5", "vehicle=cooperrider", "solver.kinks=pointwise"])) == \
        dataclasses.replace(OWN, kinks="pointwise")
    assert _solver(compose([])) == DEFAULT
    assert _solver(compose(["vehicle=hsfv1_literal"])) == DEFAULT
    # the design tool's tree too
    design = ["R=900", "H=0.12", "v=30"]
    assert _solver(compose([*design, "vehicle=cooperrider"], config_name="design")) == OWN
    assert _solver(compose(design, config_name="design")) == DEFAULT


def test_an_experiment_keeps_its_kink_reading_with_the_vehicles_solver_set():
    """Experiment paper pins solver.kinks=pointwise: with vehicle=cooperrider its jobs run at the vehicle's own solver
    set with the pinned reading, and equal the jobs of vehicle=cooperrider solver=ros34pw2_stiff (the same hashes)."""
    _, jobs = experiment_jobs(["experiment=paper", "experiment.routes=[route1]", "vehicle=cooperrider"])
    _, named = experiment_jobs(["experiment=paper", "experiment.routes=[route1]", "vehicle=cooperrider",
                                "solver=ros34pw2_stiff"])
    assert jobs and [(j.id, j.hash) for j in jobs] == [(j.id, j.hash) for j in named]
    assert all(build(j.cfg["solver"], SolverParams) == dataclasses.replace(OWN, kinks="pointwise") for j in jobs)
