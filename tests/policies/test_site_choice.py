"""Which dock and box a robot heads for (``BaselineConfig.sites``): rules, defaults, compiled."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import hhamr_env
from hhamr_arch.util.shipped import shipped_path
from policies.baseline import BaselineController
from policies.baseline.perception import compiled

HALL = str(shipped_path("controllers", "baseline-hall.yaml"))


def _controller(scenario: str, config: str | None = None, n_envs: int = 1, seed: int = 0):
    core = hhamr_env.WarehouseCore(scenario, n_envs=n_envs, seed=seed)
    kwargs = {} if config is None else {"config": config}
    ctl = BaselineController(core.scenario, n_envs, **kwargs)
    obs = core.reset(seed=seed)
    ctl.reset(obs, seed=seed, start_pose=core.start_pose_estimate.copy())
    return core, ctl, obs


def test_default_rules_leave_the_choice_to_the_percepts():
    _, ctl, obs = _controller("longhall-gen-64")
    sp = ctl.site_percepts
    rules = (sp.dock_rule, sp.box_rule, sp.stock_rule)
    assert rules == ("most_waiting", "last_listed", "most_stock")
    raw = ctl.perception(obs)
    assert sp.choose(raw, ctl._pose, obs) is None


def test_nearest_rules_pick_by_hand_worked_geometry():
    # longhall-gen-64: 40 m x 60 m, docks on the left wall, boxes A0 B0 C0 D0 A1 B1 C1 D1 on the
    # right wall (a charger after each), every site evenly along the 60 m
    core, ctl, obs = _controller("longhall-gen-64", HALL)
    sp = ctl.site_percepts
    assert (sp.dock_rule, sp.box_rule, sp.stock_rule) == (
        "nearest_waiting",
        "nearest_open",
        "nearest_stocked",
    )
    docks_y = [d.pick_point[1] for d in core.scenario.docks]
    assert docks_y == sorted(docks_y) and len(docks_y) == 4
    raw = ctl.perception(obs)
    pose = ctl._pose.copy()
    # robot 0 beside dock 3 (top), robot 1 beside dock 0 (bottom), robot 2 in the middle
    pose[0, 0, :2] = (3.0, docks_y[3])
    pose[0, 1, :2] = (3.0, docks_y[0])
    pose[0, 2, :2] = (20.0, 30.0)
    level = np.zeros_like(raw.dock_level)
    level[..., 0] = 0.5  # freight waits only at docks 0 and 1
    level[..., 1] = 0.1
    raw = dataclasses.replace(raw, dock_level=level, load=np.full_like(raw.load, -1))
    dock, box = sp.choose(raw, pose, obs)
    # robot 0 is nearest dock 3, which is empty: the nearest with freight is dock 1;
    # robot 1 stands at dock 0 (freight waiting); robot 2 is nearer dock 1 (y 22.5) than dock 0
    assert (dock[0, 0], dock[0, 1], dock[0, 2]) == (1, 0, 1)
    # the most-waiting rule would send all three to dock 0
    assert raw.dock_level[0, 0].argmax() == 0
    # loaded robots: robot 0 with type A beside box A1 (y ~ 33.75 of the 60 m wall), robot 1
    # with type A at the bottom right: the nearest A boxes differ
    boxes = {b.name: b for b in core.scenario.boxes}
    a0, a1 = boxes["box_A0"].drop_point, boxes["box_A1"].drop_point
    pose[0, 0, :2] = (38.0, a1[1])
    pose[0, 1, :2] = (38.0, a0[1])
    load = np.full_like(raw.load, -1)
    load[0, :2] = core.scenario.freight.types.index("A")
    raw = dataclasses.replace(raw, load=load)
    _, box = sp.choose(raw, pose, obs)
    names = [b.name for b in core.scenario.boxes]
    assert (names[box[0, 0]], names[box[0, 1]]) == ("box_A1", "box_A0")
    # a full box is passed over for the next accepting one (box_full then reads that box)
    full = obs.copy()
    full[0, :, sp.stock_slice.start + names.index("box_A1")] = 1.0
    _, box = sp.choose(raw, pose, full)
    assert names[box[0, 0]] == "box_A0"
    assert not sp.box_full(full, raw.load)[0, 0]


@pytest.mark.skipif(not compiled(), reason="numba JIT disabled: no compiled paths")
def test_compiled_percepts_follow_the_chosen_sites():
    core, ctl, obs = _controller("longhall-gen-64", HALL)
    sp = ctl.site_percepts
    assert sp.compiled is not None
    for _ in range(30):
        a = ctl.act(obs)
        obs = core.step(a).obs
    raw = ctl.perception(obs)
    pick = sp.choose(raw, ctl._pose, obs)
    ref = sp.reference(raw, ctl._pose, ctl._parking, ctl._inbox, pick)
    got = sp.compiled(raw, ctl._pose, ctl._parking, ctl._inbox, pick)
    for k, v in got.items():
        np.testing.assert_allclose(v, ref[k], rtol=0, atol=1e-9, err_msg=k)


def test_hall_controller_spreads_the_team_over_the_docks():
    # what the hall baseline runs: after 20 s on longhall-gen-64 the robots heading for a dock
    # head for more than one of its 4 (the default rule sends every one to the same dock)
    core, ctl, obs = _controller("longhall-gen-64", HALL)
    for _ in range(200):
        obs = core.step(ctl.act(obs)).obs
    raw = ctl.perception(obs)
    dock, _ = ctl.site_percepts.choose(raw, ctl._pose, obs)
    unloaded = raw.load[0] < 0
    assert len(set(dock[0, unloaded].tolist())) >= 2


def test_bad_site_rule_is_refused_naming_the_field(tmp_path):
    from hhamr_arch.errors import SpecError

    cfg = tmp_path / "c.yaml"
    cfg.write_text(f"extends: {HALL}\nsites: {{dock: closest}}\n")
    with pytest.raises(SpecError, match=r"sites\.dock"):
        BaselineController(hhamr_env.load_scenario("longhall-gen-64"), 1, config=str(cfg))
