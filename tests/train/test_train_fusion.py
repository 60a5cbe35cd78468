"""hhamr train fusion: a tiny run end to end, its run folder, its controller, bad configs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from policies.learned.fusion_controllers import HandcraftedFusionControl, LearnedFusionController
from policies.learned.runs import RunFolderError, read_manifest
from policies.registry import load_run, make_controller
from train import eval as ev
from train.train import TrainConfigError, check_config, load_train_config, train


@pytest.fixture(scope="module")
def fusion_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One tiny fusion run folder (configs/train/tiny-fusion.yaml), shared by the tests."""
    return train("fusion", "tiny-fusion", out=tmp_path_factory.mktemp("runs")).folder


def test_tiny_fusion_run_trains_loads_and_evaluates(fusion_run: Path, tmp_path: Path) -> None:
    m = read_manifest(fusion_run)
    assert m["kind"] == "fusion" and m["timesteps"] >= 64
    assert m["env_kwargs"] == {"mode": "residual"}
    assert m["reference_eval"]["what"].startswith("action 0 in residual mode")
    policy = yaml.safe_load((fusion_run / "policy.yaml").read_text())
    assert policy["observation_space"]["shape"] == [304]  # 94 belief + 21 x (4 + 2 x 3)
    assert policy["action_space"]["shape"] == [63]  # 3 variables x 21 behaviours
    # the folder gives the learned-fusion controller, directly and by its registered name
    ctrl = load_run(fusion_run)("tiny", 1)
    assert isinstance(ctrl, LearnedFusionController)
    named = make_controller("learned-fusion", "tiny", 1, run=fusion_run)
    assert isinstance(named, LearnedFusionController)
    control = make_controller("handcrafted-via-fusion", "tiny", 1, run=fusion_run)
    assert isinstance(control, HandcraftedFusionControl)
    assert control.options["mode"] == "residual"
    # hhamr eval --controllers baseline fusion=RUN control=handcrafted-via-fusion (the plan and
    # its paired episodes; the report's writing is the harness's own, tested elsewhere)
    plan = ev.plan_eval(
        "tiny",
        ["baseline", f"fusion={fusion_run}", "control=handcrafted-via-fusion"],
        seeds=1,
        minutes=0.1,
        out=tmp_path / "eval",
    )
    res = ev.run_plan(plan, progress=False)
    assert res.paired
    by = {r["controller"]: r for r in res.rows}
    assert set(by) == {"baseline", "fusion", "control"}
    for k in ("deliveries_per_hour", "collisions", "mean_loc_error_m"):
        if k in by["baseline"]:
            assert by["control"][k] == by["baseline"][k]  # the control is the baseline
    assert np.isfinite(float(by["fusion"]["collisions"]))


def test_a_fusion_run_is_refused_where_another_kind_is_expected(fusion_run: Path) -> None:
    with pytest.raises(RunFolderError, match="is a fusion run"):
        make_controller("learned-motivation", "tiny", 1, run=fusion_run)
    with pytest.raises(RunFolderError, match="needs a motivation run"):
        make_controller("handcrafted-via-motivation", "tiny", 1, run=fusion_run)


def _config(tmp_path: Path, **env_kwargs: object) -> Path:
    data = yaml.safe_load(Path("configs/train/tiny-fusion.yaml").read_text())
    data["env"]["kwargs"] = env_kwargs
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.mark.parametrize(
    ("env_kwargs", "words"),
    [
        ({"mode": "gain"}, ["env", "mode must be one of", "residual", "softmax"]),
        ({"logit_scale": -1.0}, ["logit_scale must be a finite number > 0"]),
        ({"floors": 0.1}, ["env.kwargs", "floors", "allowed: mode, logit_scale, floor"]),
    ],
)
def test_a_bad_fusion_config_is_refused_naming_the_field(tmp_path, env_kwargs, words) -> None:
    cfg = load_train_config(_config(tmp_path, **env_kwargs))
    with pytest.raises(TrainConfigError) as err:
        check_config("fusion", cfg)
    for w in words:
        assert w in str(err.value)


def test_shipped_fusion_presets_check(tmp_path: Path) -> None:
    study = load_train_config("fusion-factory-4")
    motivation = load_train_config("motivation-factory-4")
    assert study.kind is not None and study.kind.value == "fusion"
    assert study.n_timesteps == motivation.n_timesteps  # the study's budget
    assert study.env.scenario == "factory-4" and study.env.n_envs == motivation.env.n_envs
    venv = check_config("fusion", load_train_config("tiny-fusion"))
    assert venv.num_envs == 4
