"""Learned fusion (policies.learned.fusion): the weights, the interface and its control."""

from __future__ import annotations

import numpy as np
import pytest

from hhamr_env.warehouse.core import WarehouseCore
from policies.learned.fusion import (
    FusionInterface,
    check_weights,
    fuse,
    fusion_mask,
    handcrafted_weights,
    masked_softmax,
)
from policies.learned.fusion_vec import FusionVecEnv
from policies.learned.runs import RunFolderError
from policies.learned.warehouse import ControlledWarehouse
from policies.registry import make_controller
from train.run import controller_seed


def test_masked_softmax_gives_valid_weights_zero_outside_the_mask():
    rng = np.random.default_rng(0)
    logits = rng.normal(0.0, 5.0, (4, 3, 3, 7))
    mask = rng.random((4, 3, 3, 7)) < 0.5
    mask[0, 0, 1] = False  # a variable no behaviour touches
    w = masked_softmax(logits, mask)
    check_weights(w, mask)
    assert np.all(w[~mask] == 0.0)
    s = w.sum(axis=-1)
    np.testing.assert_allclose(s[mask.any(axis=-1)], 1.0, atol=1e-12)
    assert s[0, 0, 1] == 0.0
    # within a variable the weights follow the logits (softmax over the masked-in behaviours)
    m = mask[1, 2, 0]
    e = np.exp(logits[1, 2, 0][m] - logits[1, 2, 0][m].max())
    np.testing.assert_allclose(w[1, 2, 0][m], e / e.sum(), rtol=1e-12)
    # -inf is an exact 0; a variable without weight fuses to its default
    z = np.array([[0.0, -np.inf, 1.0]])
    w1 = masked_softmax(z, np.ones((1, 3), dtype=bool))
    assert w1[0, 1] == 0.0 and w1[0].sum() == pytest.approx(1.0)
    none = masked_softmax(np.full((2, 3), -np.inf), np.ones((2, 3), dtype=bool))
    np.testing.assert_array_equal(fuse(none, np.ones((2, 3)), np.array([0.5, -1.0])), [0.5, -1.0])
    with pytest.raises(ValueError, match="finite or -inf"):
        masked_softmax(np.array([np.nan, 0.0]), np.ones(2, dtype=bool))


@pytest.mark.parametrize(
    ("weights", "match"),
    [
        ([[0.5, 0.5, 0.0]], "outside the mask"),
        ([[1.2, -0.2]], "negative"),
        ([[0.3, 0.3]], "sum to 0.6"),
    ],
)
def test_check_weights_refuses_invalid_weights(weights, match):
    w = np.asarray(weights)
    mask = np.ones_like(w, dtype=bool)
    if w.shape[-1] == 3:
        mask[..., 1] = False
    with pytest.raises(ValueError, match=match):
        check_weights(w, mask)


def test_mask_is_active_behaviours_that_touch_the_variable():
    active = np.array([[True, True, False]])
    part = np.array([[True, False], [True, True], [True, True]])  # (B, V)
    np.testing.assert_array_equal(
        fusion_mask(active, part), [[[True, True, False], [False, True, False]]]
    )


def _warehouse(**overrides):
    wh = ControlledWarehouse("tiny", 2, seed=5, controller_overrides=overrides or None)
    wh.reset(5)
    return wh


def test_policy_actions_give_valid_weights_and_residual_zero_is_eq3_within_the_floor():
    wh = _warehouse()
    fi = FusionInterface(wh.controller, "residual", 6.0, 1e-3)
    rng = np.random.default_rng(1)
    dev = 0.0
    for _ in range(60):
        wh.controller.decide()
        inp = fi.inputs()
        a = rng.uniform(-1, 1, (2, 2, fi.n_variables * fi.n_behaviours))
        _, w, _ = fi.fused_actions(fi.logits(a, inp), inp)
        check_weights(w, inp.mask)
        check_weights(inp.handcrafted, inp.mask)
        _, w0, _ = fi.fused_actions(fi.logits(np.zeros_like(a), inp), inp)
        k = inp.mask.sum(axis=-1, keepdims=True)
        has = inp.handcrafted.sum(axis=-1, keepdims=True) > 0
        err = np.abs(np.where(has, w0 - inp.handcrafted, 0.0))
        assert np.all(err <= k * 1e-3 + 1e-15)  # (W + floor) / (1 + k floor)
        dev = max(dev, float(err.max()))
        act = wh.controller.actuation(*(inp.handcrafted_outputs[..., i] for i in range(3)))
        wh.controller.perceive(wh.core.step(act).obs)
    assert dev > 0.0  # the floor does move the weights a little


def _episode(name: str, steps: int, seed: int = 4, **kwargs):
    core = WarehouseCore("tiny", n_envs=2, seed=seed, auto_reset=False, max_cycles=steps)
    ctrl = make_controller(name, core.scenario, 2, **kwargs)
    obs = core.reset(seed=seed)
    ctrl.reset(obs, seed=controller_seed(seed), start_pose=core.start_pose_estimate.copy())
    out = []
    for _ in range(steps):
        a = ctrl.act(obs)
        out.append(np.array(a))
        obs = core.step(a).obs
    return ctrl, out, core.episode_metrics()


@pytest.mark.parametrize("overrides", [{}, {"fatigue": {"weights": "contribution"}}])
def test_eq3_weights_through_the_interface_are_the_hand_crafted_controller(overrides):
    """The control: eq. (3)'s own weights, as logits, through mask, softmax and weighted sum."""
    _, base, m_base = _episode("baseline", 300, **overrides)
    ctrl, via, m_via = _episode("handcrafted-via-fusion", 300, **overrides)
    assert ctrl.max_deviation < 1e-12  # the fused variables are eq. (3)'s to float tolerance
    for a, b in zip(base, via, strict=True):
        np.testing.assert_array_equal(a, b)
    for k in ("deliveries", "collisions", "picks"):
        if k in m_base:
            np.testing.assert_array_equal(m_base[k], m_via[k])


def test_the_equivalence_is_not_vacuous():
    """Weights that are eq. (3)'s but on the wrong variable axis change the fused output."""
    wh = _warehouse()
    fi = FusionInterface(wh.controller)
    worst = 0.0
    for _ in range(100):
        wh.controller.decide()
        inp = fi.inputs()
        z = fi.handcrafted_logits(inp)
        _, _, u = fi.fused_actions(z, inp)
        _, _, u_bad = fi.fused_actions(z[..., ::-1, :], inp)  # v and grip swapped
        np.testing.assert_allclose(u, inp.handcrafted_outputs, rtol=0, atol=1e-12)
        worst = max(worst, float(np.abs(u_bad - inp.handcrafted_outputs).max()))
        act = wh.controller.actuation(*(u[..., i] for i in range(3)))
        wh.controller.perceive(wh.core.step(act).obs)
    assert worst > 0.05


def test_a_non_table_composition_is_refused_naming_the_field():
    wh = _warehouse(composition="winner_take_all")
    with pytest.raises(ValueError, match="composition field"):
        FusionInterface(wh.controller)
    with pytest.raises(ValueError, match="composition"):
        handcrafted_weights(wh.controller.system)
    with pytest.raises(RunFolderError, match="composition"):
        make_controller("handcrafted-via-fusion", "tiny", 1, composition="winner_take_all")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"mode": "gain"}, "mode must be one of"), ({"logit_scale": 0.0}, "logit_scale must be")],
)
def test_vec_env_refuses_bad_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        FusionVecEnv("tiny", 1, **kwargs)


def test_vec_env_slots_spaces_and_reference():
    venv = FusionVecEnv("tiny", 2, max_cycles=12, seed=3)
    b, v = len(venv.behaviour_names), len(venv.variable_names)
    assert venv.num_envs == 4 and venv.action_space.shape == (v * b,)
    assert venv.observation_space.shape == (venv.features.dim,)
    assert venv.features.dim == venv.features.belief.dim + b * (4 + 2 * v)
    obs = venv.reset()
    assert obs.shape == (4, venv.features.dim)
    assert venv.observation_space.contains(obs[0])
    ref = venv.reference_actions()
    assert ref is not None and ref.shape == (4, v * b) and not ref.any()
    done_any = False
    for _ in range(12):
        obs, _rew, dones, infos = venv.step(ref)
        done_any |= bool(dones.any())
    assert done_any and "episode" in infos[0]
    with pytest.raises(ValueError, match="actions must have shape"):
        venv.step(np.zeros((4, 3)))
    assert FusionVecEnv("tiny", 1, mode="softmax").reference_actions() is None


def test_gymnasium_form_passes_the_env_checker_and_starts_at_eq3():
    import gymnasium
    from gymnasium.utils.env_checker import check_env

    import policies.learned  # noqa: F401  (registers hhamr/Fusion-v0)

    env = gymnasium.make("hhamr/Fusion-v0", scenario="tiny", max_cycles=20)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=2)
    assert obs.shape == env.observation_space.shape
    ended = False
    for _ in range(20):
        obs, _reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
        ended = terminated or truncated
        if ended:
            break
    assert ended and truncated and "episode" in info
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(env.action_space.shape))
