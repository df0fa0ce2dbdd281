"""A vehicle's own solver set: tcsim/params/vehicle/cooperrider.yaml selects solver set tight, in tcsim.load_system
and in the Hydra tree (conf/config.yaml, conf/design.yaml), while a solver named explicitly or a solver.<key>
override wins and the two-axle sets select nothing (docs/vehicles.md, "Solver settings")."""
from __future__ import annotations

import dataclasses

import pytest

import tcsim
from tcsim.parameters import _other_group, parameter_set, parameter_sets, selected_sets
from tcsim.system import SolverParams

TIGHT = parameter_set("solver", "tight")
DEFAULT = parameter_set("solver", "default")


def _solver(cfg) -> SolverParams:
    from pipeline.engine.config import build
    return build(cfg.solver, SolverParams)


def test_the_bogie_car_selects_the_tight_solver_set():
    assert selected_sets("vehicle", "cooperrider") == {"solver": "tight"}
    # tight is the default's tolerances / 10 and nothing else
    assert dataclasses.replace(TIGHT, atol_q=DEFAULT.atol_q, atol_u=DEFAULT.atol_u, rtol=DEFAULT.rtol) == DEFAULT
    assert TIGHT.rtol == pytest.approx(DEFAULT.rtol / 10, rel=1e-12)


@pytest.mark.parametrize("name", [n for n in parameter_sets("vehicle") if n != "cooperrider"])
def test_the_two_axle_sets_select_no_other_set(name):
    assert selected_sets("vehicle", name) == {}
    assert tcsim.load_system(name).solver == DEFAULT


def test_load_system_takes_the_vehicles_solver_set_unless_one_is_named():
    assert tcsim.load_system("cooperrider").solver == TIGHT
    assert tcsim.load_system("cooperrider", solver="default").solver == DEFAULT
    assert tcsim.load_system("cooperrider", solver="ros34pw2").solver == parameter_set("solver", "ros34pw2")
    assert tcsim.load_system("cooperrider", solver=DEFAULT).solver is DEFAULT
    assert tcsim.load_system().solver == DEFAULT


def test_the_hydra_tree_takes_the_vehicles_solver_set_and_the_command_line_wins():
    from pipeline.engine.config import compose

    assert _solver(compose(["vehicle=cooperrider"])) == TIGHT
    assert _solver(compose(["solver=ros34pw2", "vehicle=cooperrider"])) == parameter_set("solver", "ros34pw2")
    assert _solver(compose(["vehicle=cooperrider", "solver=default"])) == DEFAULT
    assert _solver(compose(["vehicle=cooperrider", "solver.rtol=1e-3"])) == dataclasses.replace(TIGHT, rtol=1e-3)
    assert _solver(compose(["route=route5", "vehicle=cooperrider", "solver.kinks=pointwise"])) == \
        dataclasses.replace(TIGHT, kinks="pointwise")
    assert _solver(compose([])) == DEFAULT
    # the design tool's tree too
    design = ["R=900", "H=0.12", "v=30"]
    assert _solver(compose([*design, "vehicle=cooperrider"], config_name="design")) == TIGHT
    assert _solver(compose(design, config_name="design")) == DEFAULT


def test_an_experiment_keeps_its_kink_reading_with_the_vehicles_tolerances():
    """Experiment paper pins solver.kinks=pointwise: with vehicle=cooperrider its jobs run at tight's tolerances
    with the pinned reading, and equal the jobs of vehicle=cooperrider solver=tight (the same hashes)."""
    from pipeline.engine.jobs import experiment_jobs

    _, jobs = experiment_jobs(["experiment=paper", "experiment.routes=[route1]", "vehicle=cooperrider"])
    _, named = experiment_jobs(["experiment=paper", "experiment.routes=[route1]", "vehicle=cooperrider",
                                "solver=tight"])
    assert jobs and [(j.id, j.hash) for j in jobs] == [(j.id, j.hash) for j in named]
    from tcsim.parameters import build
    assert all(build(j.cfg["solver"], SolverParams) == dataclasses.replace(TIGHT, kinks="pointwise") for j in jobs)


def test_a_bad_solver_selection_is_refused_with_the_allowed_sets():
    with pytest.raises(ValueError, match="no solver set 'nope'; allowed"):
        _other_group("vehicle", "x", {"override /solver@_global_.solver": "nope"})
    assert _other_group("vehicle", "x", {"override /solver@_global_.track": "tight"}) is None
    assert _other_group("solver", "x", {"override /vehicle@_global_.vehicle": "hsfv1"}) is None
