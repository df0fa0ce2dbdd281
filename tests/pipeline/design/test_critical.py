"""pipeline.design.critical: every variant's vehicle against its linear critical speed at the design speed.

The bogie car (linear critical speed 34.5 m/s on S1002/UIC60, docs/vehicles.md) is flagged at 44.44 m/s and not
at 25 m/s; the two-axle figure is the one `tcsim modal --sweep 5:60:1` prints (MODEL.md's literal set hunts from
about 15.8 m/s; the default hsfv1 is stable to 60 m/s); the cache answers without computing again."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
from omegaconf import OmegaConf

from pipeline.design import critical as C
from pipeline.engine.config import compose, load_system

VARIANTS = {"physical": [], "bogie_car": ["vehicle=cooperrider"]}


def _plain(v: float, *over: str) -> dict:
    return OmegaConf.to_container(compose(["R=1500", "H=0.12", f"v={v}", *over], config_name="design"), resolve=True)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("critical")


def test_the_bogie_car_is_flagged_above_its_critical_speed_and_not_below(cache):
    fast = {r["variant"]: r for r in C.critical_speeds(_plain(44.44), 44.44, VARIANTS, cache)}
    slow = {r["variant"]: r for r in C.critical_speeds(_plain(25.0), 25.0, VARIANTS, cache)}
    bogie = fast["bogie_car"]
    assert bogie["vehicle"] == "cooperrider" and bogie["contact"] == "S1002/UIC60"
    assert bogie["v_crit"] == pytest.approx(34.5, abs=0.1)          # docs/vehicles.md, tests/tcsim/test_bogie.py
    assert bogie["above"] and not slow["bogie_car"]["above"]
    assert slow["bogie_car"]["v_crit"] == bogie["v_crit"]
    assert not fast["physical"]["above"] and math.isinf(fast["physical"]["v_crit"])   # hsfv1: stable to the top
    assert fast["physical"]["v_top"] == 60.0 and C.critical_speeds(_plain(60.0), 60.0, {"physical": []},
                                                                   cache)[0]["v_top"] == 75.0
    lines = C.flag_lines(list(fast.values()))
    assert len(lines) == 1 and "bogie_car" in lines[0] and "34.50 m/s" in lines[0] and "44.44 m/s" in lines[0]
    assert C.flag_lines(list(slow.values())) == []
    heading, head, body = C.table(list(fast.values()))
    assert [r[0] for r in body] == ["physical", "bogie_car"] and body[1][-1].startswith("ABOVE")


def test_a_design_whose_own_vehicle_is_the_bogie_car_is_flagged(cache):
    rows = C.critical_speeds(_plain(44.44, "vehicle=cooperrider"), 44.44, {"physical": []}, cache)
    assert rows[0]["vehicle"] == "cooperrider" and rows[0]["above"]
    assert C.flag_lines(rows)[0].startswith("the design's own vehicle (cooperrider)")


def test_the_two_axle_figure_is_the_modal_commands(capsys, cache):
    """MODEL.md's literal two-axle set: the critical speed equals tcsim.modal.stability_sweep's on the same grid and
    the number `tcsim modal --sweep 5:60:1` prints; the default set is stable on the whole grid there too."""
    from pipeline.cli.modes import main
    from tcsim.modal import stability_sweep

    literal = load_system(["vehicle=hsfv1_literal"])
    vc = C.linear_critical_speed(literal, 60.0, cache)
    assert vc == stability_sweep(literal, np.arange(5.0, 61.0, 1.0))["v_crit_linear"]
    assert 15.0 < vc < 16.5                                          # docs/dynamics.md: unstable from 15.9 m/s
    assert main(["--sweep", "5:60:1", "--set", "vehicle=hsfv1_literal"]) == 0
    printed = float(re.search(r"linear critical speed: ([0-9.]+) m/s", capsys.readouterr().out).group(1))
    assert printed == pytest.approx(vc, abs=0.006)
    assert math.isinf(C.linear_critical_speed(load_system([]), 60.0, cache))


def test_the_critical_speed_is_cached_per_vehicle_contact_and_track(cache):
    system = load_system(["vehicle=cooperrider"])
    first = C.linear_critical_speed(system, 60.0, cache)
    assert list((cache / "critical_speed").glob("*.json"))
    C.clear_memory()
    n = C.STATS["computed"]
    assert C.linear_critical_speed(system, 60.0, cache) == first     # from the file
    assert C.linear_critical_speed(system, 60.0) == first            # from memory
    assert C.STATS["computed"] == n
    other = load_system(["vehicle=cooperrider", "vehicle.bogie.c_y=3.0e4"])
    C.linear_critical_speed(other, 60.0, cache)                      # another vehicle: another key
    assert C.STATS["computed"] == n + 1
    with pytest.raises(ValueError, match="v_top"):
        C.linear_critical_speed(system, 1.0)
