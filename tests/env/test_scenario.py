from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import hhamr_env
from hhamr_env import ScenarioError, load_scenario, scenarios
from hhamr_env.warehouse.core import WarehouseCore
from hhamr_env.warehouse.types import Resource


def test_presets_listed_and_valid() -> None:
    names = scenarios()
    assert {"factory-4", "hetero-6", "hall-32", "tiny"} <= set(names)
    for name in names:
        sc = load_scenario(name)
        assert sc.name == name
    assert load_scenario("factory-4").n_robots == 4
    assert load_scenario("hall-32").n_robots >= 32
    hetero = load_scenario("hetero-6").robot_types_of_team()
    assert {"kertrolbot", "yair"} <= set(hetero)


def test_default_scenario_is_factory_4() -> None:
    sc = load_scenario()
    assert sc.name == "factory-4"
    assert len(sc.docks) == 1 and len(sc.chargers) == 1 and len(sc.boxes) == 3
    assert set(sc.robot_types_of_team()) == {"kertrolbot"}


def test_robot_types_carry_resources() -> None:
    sc = load_scenario("hetero-6")
    k = sc.robot_types["kertrolbot"]
    y = sc.robot_types["yair"]
    assert {Resource.GRIPPER, Resource.IR_RING} <= set(k.resources)
    assert {Resource.GRIPPER, Resource.LASER} <= set(y.resources)
    assert k.ir_ring is not None and k.laser is None
    assert y.laser is not None and y.laser.count == 32
    assert k.max_speed < y.max_speed


def test_unknown_name_lists_known() -> None:
    with pytest.raises(ScenarioError, match=r"known scenarios: \[.*'factory-4'.*'tiny'"):
        load_scenario("factory-5")


def test_overrides_alias_nested_and_double_underscore() -> None:
    sc = load_scenario("factory-4", n_robots=8, battery__capacity=50.0, **{"docks.0.capacity": 3})
    assert sc.n_robots == 8
    assert sc.battery.capacity == 50.0
    assert sc.docks[0].capacity == 3
    sc = load_scenario("tiny", **{"robot_types.kertrolbot.max_speed": 0.2})
    assert sc.robot_types["kertrolbot"].max_speed == 0.2
    # the rest of the built-in type survives a partial override
    assert sc.robot_types["kertrolbot"].ir_ring is not None


def test_override_errors_name_field_and_allowed() -> None:
    with pytest.raises(ScenarioError) as err:
        load_scenario("factory-4", n_robots=0, **{"battery.capcity": 3.0})
    msg = str(err.value)
    assert "factory-4.yaml" in msg
    assert "robots.count" in msg and "greater than or equal to 1" in msg
    assert "battery.capcity: unknown field" in msg and "'capacity'" in msg
    with pytest.raises(
        ScenarioError, match=r"initial_phase.*'heavy', 'normal', 'none' or 'stationary'"
    ):
        load_scenario("tiny", **{"freight.arrival.initial_phase": "busy"})
    with pytest.raises(ScenarioError, match=r"robots.types.0: unknown robot type 'rover'; allowed"):
        load_scenario("tiny", **{"robots.types": ["rover"]})
    with pytest.raises(ScenarioError, match=r"docks.0 is a list|index"):
        load_scenario("tiny", **{"docks.7.capacity": 3})


@pytest.mark.parametrize(
    ("override", "pattern"),
    [
        ({"boxes.1.accepts": ["A"]}, r"freight.types \['B'\] are accepted by no box"),
        ({"boxes.0.accepts": ["Z"]}, r"boxes.0.accepts: unknown \['Z'\]; allowed .*\['A', 'B'\]"),
        ({"landmarks.1.id": 0}, r"landmarks: ids must be unique"),
        ({"docks.0.pick_point": [9.0, 1.0]}, r"docks.0.pick_point.*outside the hall"),
        ({"robots.spawn.region": [[2.0, 1.0], [1.0, 3.0]]}, r"x0 < x1"),
        ({"hall.walls": [{"start": [1, 1], "end": [2, 2]}]}, r"horizontal or vertical"),
        ({"battery.charge_rate": 0.01}, r"charge_rate must exceed"),
        ({"obstacles.0.kind": "triangle"}, r"obstacles.0"),
        ({"robot_types.kertrolbot.laser": {"count": 4, "range": 2.0, "fov_deg": 90.0}}, r"'laser'"),
        ({"robot_types.custom": {"base": "tank"}}, r"unknown base type 'tank'; allowed"),
        # box stock and dispatch areas
        ({"boxes.0.capacity": 0}, r"boxes.0.capacity: Input should be greater than or equal to 1"),
        ({"boxes.1.pickable": "sometimes"}, r"boxes.1.pickable: Input should be a valid boolean"),
        (
            {"boxes.0.initial_stock": 20},
            r"boxes.0: initial_stock 20 exceeds capacity 16; lower initial_stock or raise",
        ),
        ({"boxes.0.initial_stock": -1}, r"boxes.0.initial_stock: Input should be greater than"),
        ({"dispatch.0.drop_point": [7.0, 0.5]}, r"dispatch.0.drop_point.*outside the hall"),
        ({"dispatch.0.name": "box_A"}, r"dispatch.0.name: 'box_A' already used by boxes.0"),
        (
            {"dispatch.0.colour": "red"},
            r"dispatch.0.colour: unknown field 'colour'; allowed fields are "
            r"\['body', 'drop_point', 'facing_deg', 'name'\]",
        ),
        ({"dispatch.0.facing_deg": None}, r"dispatch.0.facing_deg: Input should be a valid number"),
        ({"rewards.dispatch": "lots"}, r"rewards.dispatch: Input should be a valid number"),
    ],
)
def test_validation_errors(override: dict, pattern: str) -> None:
    with pytest.raises(ScenarioError, match=pattern):
        load_scenario("tiny", **override)


def test_box_and_dispatch_defaults() -> None:
    sc = load_scenario("tiny")
    assert [(b.capacity, b.pickable, b.initial_stock) for b in sc.boxes] == [(16, False, 0)] * 2
    assert sc.rewards.dispatch == 1.0
    assert [a.name for a in sc.dispatch] == ["dispatch"]
    # the paper's factory and the larger presets store freight in pickable boxes and dispatch it
    for name in ("factory-4", "hetero-6", "hall-32"):
        preset = load_scenario(name)
        assert all(b.pickable and b.capacity == 16 for b in preset.boxes), name
        assert len(preset.dispatch) == 1, name
    # dispatch areas are optional
    bare = load_scenario("tiny", dispatch=[])
    assert bare.dispatch == ()
    assert WarehouseCore(bare, 1).layout["contacts"].size == 5


def test_custom_robot_type_with_base() -> None:
    sc = load_scenario(
        "tiny",
        **{
            "robot_types.slow_yair": {"base": "yair", "max_speed": 0.3},
            "robots.types": ["slow_yair"],
        },
    )
    assert sc.robot_types["slow_yair"].max_speed == 0.3
    assert sc.robot_types["slow_yair"].laser is not None
    assert sc.robot_types_of_team() == ["slow_yair", "slow_yair"]


def test_geometry_checked_at_construction() -> None:
    # pick point so close to the dock body that a yair (r = 0.3) cannot put its gripper there
    with pytest.raises(ScenarioError, match=r"docks.0.pick_point .* not reachable by a yair"):
        WarehouseCore("tiny", **{"robots.types": ["yair"], "docks.0.pick_point": [0.55, 3.8]})
    with pytest.raises(ScenarioError, match=r"robots.count = 40 does not fit.*spawn.region"):
        WarehouseCore("tiny", n_robots=40)
    with pytest.raises(ScenarioError, match=r"robots.starts.1 .* overlaps robots.starts.0"):
        WarehouseCore("tiny", **{"robots.starts": [[1.2, 1.5, 0.0], [1.3, 1.5, 0.0]]})
    with pytest.raises(ScenarioError, match=r"robots.starts.0 .* into an obstacle or wall"):
        WarehouseCore("tiny", **{"robots.starts": [[2.5, 2.1, 0.0]]})
    with pytest.raises(ScenarioError, match=r"chargers.0.center .* inside an obstacle"):
        WarehouseCore("tiny", **{"chargers.0.center": [2.5, 2.0]})
    # dispatch drop point (0.2, 0.5) facing south, 0.2 m from the west wall: the robot centre is
    # r above it, (0.2, 0.5 + r); a kertrolbot (r = 0.15) clears the wall by 0.2 >= 0.15, a
    # yair (r = 0.3) would overlap it (0.2 < 0.3)
    with pytest.raises(ScenarioError, match=r"dispatch.0.drop_point .* not reachable by a yair"):
        WarehouseCore("tiny", **{"robots.types": ["yair"], "dispatch.0.drop_point": [0.2, 0.5]})
    WarehouseCore("tiny", **{"dispatch.0.drop_point": [0.2, 0.5]})  # fine for kertrolbots


def test_yaml_file_errors(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nhall: [1, 2\n")
    with pytest.raises(ScenarioError, match=r"bad\.yaml: line 3, column 1: invalid YAML"):
        load_scenario(bad)
    missing = tmp_path / "missing.yaml"
    with pytest.raises(ScenarioError, match=r"does not exist"):
        load_scenario(missing)
    partial = tmp_path / "partial.yaml"
    partial.write_text("name: partial\nhall: {size: [3, 3]}\n")
    with pytest.raises(ScenarioError) as err:
        load_scenario(partial)
    assert "partial.yaml" in str(err.value)
    assert "docks: required field is missing" in str(err.value)


def test_round_trip_of_loaded_scenario() -> None:
    sc = load_scenario("hetero-6")
    again = load_scenario(sc, n_robots=3)
    assert again.n_robots == 3
    assert again.robot_types == sc.robot_types
    assert hhamr_env.load_scenario is load_scenario


def test_explicit_starts_and_random_spawn() -> None:
    core = WarehouseCore("tiny", 16, seed=0, **{"robots.starts": [[1.2, 1.5, 90.0]]})
    core.reset()
    pose = core.true_pose
    np.testing.assert_allclose(pose[:, 0], np.tile([1.2, 1.5, np.pi / 2], (16, 1)))
    (x0, y0), (x1, y1) = core.scenario.robots.spawn.region
    assert ((pose[:, 1, 0] >= x0) & (pose[:, 1, 0] <= x1)).all()
    assert ((pose[:, 1, 1] >= y0) & (pose[:, 1, 1] <= y1)).all()
    assert np.unique(pose[:, 1, 0]).size == 16  # drawn anew for every env
    assert (np.hypot(*(pose[:, 0, :2] - pose[:, 1, :2]).T) >= 0.35).all()


def test_save_yaml_round_trip(tmp_path: Path) -> None:
    sc = load_scenario("hetero-6", n_robots=5, **{"robot_types.yair.max_speed": 0.6})
    path = sc.save_yaml(tmp_path / "saved" / "hetero.yaml")
    again = load_scenario(path)
    assert again.to_dict() == sc.to_dict()
    assert again.source == str(path)
