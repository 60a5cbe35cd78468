"""Controls: the hand-crafted decisions through a learned interface (policies.learned.controls)."""

from __future__ import annotations

import numpy as np
import pytest

from hhamr_env.warehouse.core import WarehouseCore
from policies.learned.runs import RunFolderError
from policies.registry import make_controller
from train.run import controller_seed


def _actions(name: str, steps: int, seed: int = 4, scenario=None, **kwargs):
    core = WarehouseCore(
        "tiny", n_envs=2, seed=seed, auto_reset=False, max_cycles=steps, **(scenario or {})
    )
    ctrl = make_controller(name, core.scenario, 2, **kwargs)
    obs = core.reset(seed=seed)
    ctrl.reset(obs, seed=controller_seed(seed), start_pose=core.start_pose_estimate.copy())
    out, missions = [], []
    for _ in range(steps):
        a = ctrl.act(obs)
        out.append(np.array(a))
        missions.append(np.array(ctrl.diagnostics()["mission"]))
        obs = core.step(a).obs
    return ctrl, out, missions


def test_motivation_control_is_the_hand_crafted_controller_step_for_step():
    _, base, _ = _actions("baseline", 300)
    ctrl, via, _ = _actions("handcrafted-via-motivation", 300)
    assert ctrl.learned_motivation is not None  # the learned interface ran
    for a, b in zip(base, via, strict=True):
        np.testing.assert_array_equal(a, b)


def test_tactic_control_takes_the_hand_crafted_decision_on_the_schedule():
    low = {"battery.initial": [0.12, 0.2]}  # robots that must go to charge: missions change
    ctrl, _, missions = _actions("handcrafted-via-tactic", 600, scenario=low, decision_period_s=2.0)
    assert ctrl.schedule.max_ticks == 20  # 2 s at 10 Hz
    agreement = ctrl.handcrafted_agreement
    np.testing.assert_array_equal(agreement, np.ones(2))
    # a mission changes only on the step after a decision: at ticks 1, 21, 41, ...
    m = np.stack(missions)
    changed = np.flatnonzero((m[1:] != m[:-1]).any(axis=(1, 2))) + 1
    assert changed.size > 0
    assert set(changed % 20) == {1}
    # the hand-crafted controller itself reassigns at once (its first change is earlier)
    _, _, direct = _actions("baseline", 600, scenario=low)
    d = np.stack(direct)
    first = np.flatnonzero((d[1:] != d[:-1]).any(axis=(1, 2)))[0] + 1
    assert first < changed[0]


def test_controls_refuse_runs_of_another_kind(runs):
    with pytest.raises(RunFolderError, match="needs a tactic run"):
        make_controller("handcrafted-via-tactic", "tiny", 1, run=runs["motivation"])
    with pytest.raises(RunFolderError, match="needs a motivation run"):
        make_controller("handcrafted-via-motivation", "tiny", 1, run=runs["tactic"])


def test_tactic_control_takes_the_runs_schedule(runs):
    from policies.learned.runs import read_manifest

    ctrl = make_controller("handcrafted-via-tactic", "tiny", 1, run=runs["tactic"])
    kw = read_manifest(runs["tactic"])["env_kwargs"]
    assert ctrl.options["decision_period_s"] == kw.get("decision_period_s", 5.0)
    faster = make_controller(
        "handcrafted-via-tactic", "tiny", 1, run=runs["tactic"], decision_period_s=1.0
    )
    assert faster.schedule.max_ticks == 10


def test_override_mode_has_no_hand_crafted_action():
    from policies.learned.controls import HandcraftedMotivationControl

    with pytest.raises(RunFolderError, match="only the residual interface"):
        HandcraftedMotivationControl("tiny", 1, options={"mode": "override"})


def test_runs_and_controls_take_another_controller_config(runs, tmp_path):
    """``RUN:config=FILE`` runs a run's policy (or its control) inside another controller config,
    for a folder whose own config a later version reads differently."""
    import shutil

    import yaml

    from policies.registry import load_run

    controls = {"motivation": "handcrafted-via-motivation", "tactic": "handcrafted-via-tactic"}
    for kind, control in controls.items():
        other = tmp_path / kind
        shutil.copytree(runs[kind] / "controller", other)
        doc = yaml.safe_load((other / "baseline.yaml").read_text(encoding="utf-8"))
        own_radius = doc["queue_radius"]
        assert own_radius != 0.75
        doc["queue_radius"] = 0.75
        (other / "baseline.yaml").write_text(yaml.safe_dump(doc), encoding="utf-8")
        factory = load_run(runs[kind])
        assert factory("tiny", 1).baseline.config.queue_radius == own_radius
        moved = factory("tiny", 1, config=other / "baseline.yaml")
        assert moved.baseline.config.queue_radius == 0.75
        ctrl = make_controller(control, "tiny", 1, run=runs[kind], config=other / "baseline.yaml")
        assert ctrl.baseline.config.queue_radius == 0.75
