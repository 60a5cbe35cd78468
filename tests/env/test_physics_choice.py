"""Choosing the physics: ``physics: 2d | mujoco`` through every entry point (issue 12)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest

import hhamr_env
from hhamr_env.mujoco_core import MujocoCore
from hhamr_env.warehouse.core import WarehouseCore
from hhamr_env.warehouse.corebase import core_class, make_core

SEED = 7


def _assert_same_start(obs_2d: np.ndarray, obs_mj: np.ndarray) -> None:
    # the cores promise one initial world per seed: the same first observation (to 1 mm, the
    # bound the MuJoCo parity test holds for robots standing still)
    assert obs_2d.shape == obs_mj.shape
    np.testing.assert_allclose(obs_mj, obs_2d, atol=1e-3)


def test_parallel_and_aec_envs_take_physics_and_start_in_the_same_world() -> None:
    envs = {p: hhamr_env.parallel_env("factory-4", physics=p) for p in ("2d", "mujoco")}
    assert type(envs["2d"].core) is WarehouseCore
    assert type(envs["mujoco"].core) is MujocoCore
    assert envs["mujoco"].scenario.physics == "mujoco"
    first = {p: e.reset(seed=SEED)[0] for p, e in envs.items()}
    for agent in envs["2d"].possible_agents:
        _assert_same_start(first["2d"][agent], first["mujoco"][agent])
    aec = hhamr_env.env("factory-4", physics="mujoco")
    aec.reset(seed=SEED)
    assert type(aec.unwrapped.core) is MujocoCore
    _assert_same_start(first["2d"]["robot_0"], aec.observe("robot_0"))
    par = hhamr_env.make("hhamr/Warehouse-v0", physics="mujoco")
    assert type(par.core) is MujocoCore


def test_the_gymnasium_id_and_the_vecenv_take_physics() -> None:
    obs = {}
    for p in ("2d", "mujoco"):
        env = gymnasium.make(hhamr_env.WAREHOUSE_SINGLE_V0, physics=p)
        assert type(env.unwrapped.core) is core_class(p)  # type: ignore[attr-defined]
        obs[p] = env.reset(seed=SEED)[0]
    _assert_same_start(obs["2d"], obs["mujoco"])
    from hhamr_env.vec import WarehouseVecEnv

    vec = {p: WarehouseVecEnv("factory-4", 2, seed=SEED, physics=p) for p in ("2d", "mujoco")}
    assert type(vec["mujoco"].core) is MujocoCore
    _assert_same_start(vec["2d"].reset(), vec["mujoco"].reset())


def test_make_core_reads_the_scenario_field_and_core_classes_keep_their_physics(
    tmp_path: Path,
) -> None:
    path = hhamr_env.load_scenario("factory-4", physics="mujoco").save_yaml(tmp_path / "mj.yaml")
    assert "physics: mujoco" in path.read_text()
    core = make_core(str(path), 2, seed=0)
    assert type(core) is MujocoCore and core.n_envs == 2
    assert type(make_core(str(path), physics="2d")) is WarehouseCore  # the keyword wins
    # a core class is one physics: built directly, it records its own
    assert WarehouseCore(str(path)).scenario.physics == "2d"
    assert MujocoCore("factory-4").scenario.physics == "mujoco"
    # core_factory= keeps working, with the scenario's default physics
    env = hhamr_env.parallel_env("factory-4", core_factory=MujocoCore)
    assert type(env.core) is MujocoCore


def test_a_core_class_refuses_the_other_physics_and_points_to_make_core() -> None:
    with pytest.raises(ValueError, match=r"WarehouseCore runs physics '2d'.*make_core") as exc:
        WarehouseCore("factory-4", physics="mujoco")
    assert "physics='mujoco'" in str(exc.value)
    with pytest.raises(ValueError, match=r"MujocoCore runs physics 'mujoco'"):
        MujocoCore("factory-4", physics="2d")


@pytest.mark.parametrize(
    "build",
    [
        lambda: hhamr_env.parallel_env("factory-4", physics="bullet"),
        lambda: make_core("factory-4", physics="bullet"),
        lambda: hhamr_env.load_scenario("factory-4", physics="bullet"),
    ],
)
def test_a_bad_physics_is_refused_naming_the_field_and_the_allowed_values(build: Any) -> None:
    with pytest.raises(hhamr_env.ScenarioError) as exc:
        build()
    msg = str(exc.value)
    assert "physics: Input should be '2d' or 'mujoco' (got 'bullet')" in msg
    assert "factory-4.yaml" in msg


def test_core_class_refuses_an_unknown_name() -> None:
    with pytest.raises(ValueError, match=r"physics must be one of \['2d', 'mujoco'\], got 'x'"):
        core_class("x")


def test_mujoco_is_imported_only_for_the_mujoco_physics() -> None:
    code = (
        "import sys, hhamr_env\n"
        "env = hhamr_env.parallel_env('factory-4'); env.reset(seed=0)\n"
        "assert 'mujoco' not in sys.modules, 'the 2D env imported mujoco'\n"
        "env = hhamr_env.parallel_env('factory-4', physics='mujoco')\n"
        "assert 'mujoco' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_the_robot_type_body_sets_the_mujoco_masses_and_the_2d_core_ignores_it() -> None:
    import mujoco

    heavy = {"robot_types.kertrolbot.body.mass": 9.0, "robot_types.kertrolbot.body.wheel_kv": 1.5}
    sc = hhamr_env.load_scenario("factory-4", **heavy)
    body = sc.robot_body("kertrolbot")
    assert (body.mass, body.wheel_kv, body.wheel_radius) == (9.0, 1.5, 0.035)  # rest: defaults
    assert hhamr_env.load_scenario("factory-4").robot_body("yair").mass == 25.0
    m = MujocoCore(sc).model
    chassis = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "robot_0_chassis")
    assert m.body_mass[m.geom_bodyid[chassis]] == pytest.approx(9.0 + 2 * 0.01)  # + casters
    motor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "robot_0_left_motor")
    assert m.actuator_gainprm[motor, 0] == pytest.approx(1.5)
    # the 2D core's robots are kinematic discs: the same trajectory whatever the body
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (20, 1, 4, 3))
    obs = []
    for overrides in ({}, heavy):
        core = WarehouseCore("factory-4", seed=1, **overrides)
        core.reset(1)
        obs.append([core.step(a).obs.copy() for a in actions])
    np.testing.assert_array_equal(obs[0], obs[1])
    with pytest.raises(hhamr_env.ScenarioError, match=r"robot_types.yair.body.mass: Input should"):
        hhamr_env.load_scenario("factory-4", **{"robot_types.yair.body.mass": 0.0})


def test_run_and_claims_take_physics_and_record_it(tmp_path: Path) -> None:
    import json

    from typer.testing import CliRunner

    from train.cli import app

    cli = CliRunner()
    out = tmp_path / "run.json"
    base = ["run", "--max-cycles", "5", "--no-progress", "--json", str(out)]
    res = cli.invoke(app, [*base, "--physics", "mujoco"])
    assert res.exit_code == 0, res.output
    assert json.loads(out.read_text())["settings"]["physics"] == "mujoco"
    assert cli.invoke(app, base).exit_code == 0
    assert json.loads(out.read_text())["settings"]["physics"] == "2d"
    bad = cli.invoke(app, [*base, "--physics", "bullet"])
    assert bad.exit_code == 2 and "must be one of 2d, mujoco, got 'bullet'" in bad.output
    claims = tmp_path / "claims.json"
    args = ["claims", "--seeds", "1", "--minutes", "0.01", "--conditions", "baseline"]
    res = cli.invoke(app, [*args, "--physics", "mujoco", "--no-progress", "--json", str(claims)])
    assert res.exit_code == 0, res.output
    assert (
        "'physics': 'mujoco'" in claims.read_text() or '"physics": "mujoco"' in claims.read_text()
    )


def test_an_eval_preset_and_the_learned_warehouse_take_physics() -> None:
    from policies.learned.warehouse import ControlledWarehouse
    from train.eval import EvalPreset, plan_eval

    pre = EvalPreset.model_validate({"physics": "mujoco", "controllers": ["idle"]})
    plan = plan_eval("factory-4", seeds=1, minutes=0.01, out=None, preset=pre)
    assert plan.scenario.physics == "mujoco"
    cli_wins = plan_eval(
        "factory-4", seeds=1, minutes=0.01, out=None, preset=pre, overrides={"physics": "2d"}
    )
    assert cli_wins.scenario.physics == "2d"
    cw = ControlledWarehouse("factory-4", 1, seed=0, scenario_overrides={"physics": "mujoco"})
    assert type(cw.core) is MujocoCore
    with pytest.raises(ValueError, match="uncontrolled robots"):
        ControlledWarehouse(
            "factory-4", scenario_overrides={"physics": "mujoco"}, uncontrolled=(1,)
        )
