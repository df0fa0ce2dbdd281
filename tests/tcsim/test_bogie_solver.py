"""A vehicle's own solver set in tcsim (no Hydra): tcsim/params/vehicle/cooperrider.yaml selects solver set
ros34pw2_stiff, tcsim.load_system takes it where no solver is named, a solver named explicitly wins, and the
two-axle sets select nothing (docs/vehicles.md, "Solver settings"; the Hydra tree's side:
tests/pipeline/engine/test_vehicle_solver.py)."""
from __future__ import annotations

import dataclasses
import shutil

import pytest

import tcsim
from tcsim import parameters
from tcsim.parameters import PARAMS_DIR, load_params, parameter_set, parameter_sets, selected_sets

OWN = parameter_set("solver", "ros34pw2_stiff")      # the bogie car's own solver set
TIGHT = parameter_set("solver", "tight")
DEFAULT = parameter_set("solver", "default")


def test_the_bogie_car_selects_its_own_solver_set():
    assert selected_sets("vehicle", "cooperrider") == {"solver": "ros34pw2_stiff"}
    # ros34pw2_stiff is ros34pw2 with half its tolerances, its own step cap and fast-DOF weight and the default's
    # Jacobian interval, and nothing else
    r34 = parameter_set("solver", "ros34pw2")
    assert OWN.method == "ros34pw2" and OWN.step == 0.006 and OWN.error_fast_weight == 0.1
    assert OWN.jac_every == DEFAULT.jac_every      # the Jacobian interval it was measured with, not ros34pw2's
    assert (OWN.atol_q, OWN.atol_u, OWN.rtol) == (r34.atol_q / 2, r34.atol_u / 2, r34.rtol / 2)
    assert dataclasses.replace(OWN, step=r34.step, jac_every=r34.jac_every, error_fast_weight=r34.error_fast_weight, atol_q=r34.atol_q,
                               atol_u=r34.atol_u, rtol=r34.rtol) == r34
    # the selection is no vehicle parameter
    assert "defaults" not in load_params("vehicle", "cooperrider")


@pytest.mark.parametrize("name", [n for n in parameter_sets("vehicle") if n != "cooperrider"])
def test_the_two_axle_sets_select_no_other_set(name):
    assert selected_sets("vehicle", name) == {}
    assert tcsim.load_system(name).solver == DEFAULT


def test_load_system_takes_the_vehicles_solver_set_unless_one_is_named():
    assert tcsim.load_system("cooperrider").solver == OWN
    assert tcsim.load_system("cooperrider", solver="default").solver == DEFAULT
    assert tcsim.load_system("cooperrider", solver="tight").solver == TIGHT
    assert tcsim.load_system("cooperrider", solver=DEFAULT).solver is DEFAULT
    assert tcsim.load_system().solver == DEFAULT


@pytest.fixture
def params_copy(tmp_path, monkeypatch):
    """A copy of the shipped parameter sets in which a test may add a vehicle file."""
    root = tmp_path / "params"
    shutil.copytree(PARAMS_DIR, root, ignore=shutil.ignore_patterns("*.py", "__pycache__"))
    monkeypatch.setattr(parameters, "PARAMS_DIR", root)
    return root


def test_a_bad_solver_selection_is_refused_with_the_allowed_sets(params_copy):
    base = (params_copy / "vehicle" / "cooperrider.yaml").read_text()
    bad = base.replace("override /solver@_global_.solver: ros34pw2_stiff", "override /solver@_global_.solver: nope")
    (params_copy / "vehicle" / "bad.yaml").write_text(bad)
    with pytest.raises(ValueError, match=r"no solver set 'nope'; allowed: \[.*'tight'"):
        load_params("vehicle", "bad")
    with pytest.raises(ValueError, match="no solver set 'nope'"):
        selected_sets("vehicle", "bad")
    wrong = base.replace("override /solver@_global_.solver", "override /solver@_global_.track")
    (params_copy / "vehicle" / "wrong.yaml").write_text(wrong)
    with pytest.raises(ValueError, match="a defaults entry must name a set of the same group"):
        load_params("vehicle", "wrong")
    # a vehicle that starts from cooperrider inherits its selection
    (params_copy / "vehicle" / "child.yaml").write_text("defaults: [cooperrider, _self_]\nname: child\n")
    assert selected_sets("vehicle", "child") == {"solver": "ros34pw2_stiff"}
    assert tcsim.load_system("child").solver == OWN
