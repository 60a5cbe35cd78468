"""Odometry distrusted during bumper contacts (``contact_inflation``), and ``Localiser.inflate``."""

from __future__ import annotations

import numpy as np
import pytest

from hhamr_arch.errors import SpecError
from hhamr_arch.modules import make_localiser
from hhamr_env.warehouse.core import WarehouseCore
from policies.baseline.controller import BaselineController, load_baseline_config
from tests.env.helpers import FixedWorld

LANDMARKS = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]])


@pytest.mark.parametrize("method", ["ekf", "ukf"])
def test_inflate_grows_each_robot_s_std_by_the_given_amount(method: str) -> None:
    loc = make_localiser(method, LANDMARKS)
    loc.reset(np.zeros((1, 2, 3)), np.full((1, 2, 3), 0.1), np.random.default_rng(0))
    loc.inflate(np.array([[0.5, 0.0]]), np.array([[0.2, 0.0]]))
    _, cov = loc.estimate()
    std = np.sqrt(np.diagonal(cov, axis1=-2, axis2=-1))[0]
    assert np.allclose(std[0], [0.6, 0.6, 0.3]) and np.allclose(std[1], [0.1, 0.1, 0.1])


def test_inflate_is_refused_where_the_filter_cannot_and_checks_its_input() -> None:
    pf = make_localiser({"method": "particle", "n_particles": 50}, LANDMARKS)
    pf.reset(np.zeros((1, 2, 3)), np.full((1, 2, 3), 0.1), np.random.default_rng(0))
    with pytest.raises(NotImplementedError, match="EKF and UKF"):
        pf.inflate(np.zeros((1, 2)), np.zeros((1, 2)))
    ekf = make_localiser("ekf", LANDMARKS)
    ekf.reset(np.zeros((1, 2, 3)), np.full((1, 2, 3), 0.1), np.random.default_rng(0))
    with pytest.raises(ValueError, match="position_std must have shape"):
        ekf.inflate(np.zeros(2), np.zeros((1, 2)))
    with pytest.raises(ValueError, match="heading_std must be finite and >= 0"):
        ekf.inflate(np.zeros((1, 2)), np.full((1, 2), -1.0))


def test_preset_is_the_baseline_with_contact_inflation_and_the_back_off_on() -> None:
    base, folder = load_baseline_config(None)
    cfg, cfg_folder = load_baseline_config("configs/controllers/baseline-contact.yaml")
    assert base.contact_inflation is None
    assert cfg.contact_inflation is not None and cfg.contact_inflation.position_rate == 0.4
    files = {"behaviours", "coordination", "contact_inflation"}
    assert cfg.model_dump(exclude=files) == base.model_dump(exclude=files)
    # the default's coordination file, named relative to each config
    assert (cfg_folder / cfg.coordination).resolve() == (folder / base.coordination).resolve()
    # the default's behaviours plus the bumper back-off (tests/policies/test_bumper_back_off.py)
    assert (cfg_folder / cfg.behaviours).resolve() == (
        folder / base.behaviours
    ).resolve().with_name("behaviours-contact.yaml")


def test_contact_inflation_needs_a_gaussian_localiser_and_valid_rates() -> None:
    with pytest.raises(SpecError, match=r"contact_inflation.*ekf or ukf"):
        BaselineController(
            "factory-4",
            1,
            localisation={"method": "particle", "n_particles": 50},
            contact_inflation={},
        )
    with pytest.raises(SpecError, match="position_rate"):
        BaselineController("factory-4", 1, contact_inflation={"position_rate": -1.0})


def _uncertainty_after_pressing(contact_inflation: object) -> tuple[np.ndarray, np.ndarray]:
    """Robot 0 of factory-4 against the bottom wall for 2 s; its uncertainty and bumper."""
    world = FixedWorld(
        [(1.0, 0.151, -90.0), (3.0, 4.0, 0.0), (5.0, 4.0, 0.0), (4.0, 6.8, 0.0)], max_queue=8
    )
    core = WarehouseCore("factory-4", 1, generator=world, max_cycles=40)
    ctrl = BaselineController(core.scenario, 1, contact_inflation=contact_inflation)
    obs = core.reset(seed=0)
    ctrl.reset(obs, seed=0, start_pose=core.start_pose_estimate.copy())
    bumper = []
    for _ in range(20):
        ctrl.act(obs)
        bumper.append(bool(ctrl.last_raw.bumper[0, 0]))
        obs = core.step(np.zeros((1, 4, 3))).obs  # the robots stand: only the wall touches
    return ctrl.localiser.uncertainty()[0], np.array(bumper)


def test_a_robot_in_contact_grows_its_uncertainty_and_the_others_do_not() -> None:
    off, bumper = _uncertainty_after_pressing(None)
    on, _ = _uncertainty_after_pressing({"position_rate": 0.4, "heading_rate": 0.5})
    assert bumper[1:].all()  # robot 0 touches the wall from the first step on
    # 2 s in contact: the position std grows by up to 0.8 m on x and y (landmarks shrink it)
    assert on[0] > off[0] + 0.1
    assert np.allclose(on[1:], off[1:])
