"""A plain Stable-Baselines3 model as a controller: every robot driven by the model.

For a model trained with SB3 directly on :class:`hhamr_env.WarehouseVecEnv` (one slot per
robot), not with ``hhamr train``. **The observation** is the VecEnv's robot-slot observation:
one robot's raw ``(obs_dim,)`` float32 vector (the layout of ``docs/environment.md``; 86
entries on ``factory-4``), the same as the PettingZoo env's per agent, so a model trained on
``WarehouseVecEnv(scenario)`` runs on that scenario (and on any other whose robots have the
same sensors, i.e. the same ``obs_dim``). Every robot of every env is one row of one batched
``model.predict(..., deterministic=True)``; actions are clipped to ``[-1, 1]``. With
``vecnormalize=PATH`` (SB3's ``VecNormalize.save`` file) the observations are normalised with
its statistics first, as during training.

**Trust** (docs/security.md): SB3's ``PPO.load`` unpickles the zip's ``data`` entry
(cloudpickle) and ``VecNormalize`` files are pickles; either can run any code it carries. So
this controller loads only the files it is given, and only with ``trust=True``
(``sb3:PATH.zip,trust=true`` or ``hhamr eval --trust-run-folder``; ``hhamr run --controller sb3
--controller-arg model=PATH.zip --controller-arg trust=true``); without it the message says
why and how. Run folders written by ``hhamr train`` never need it (they are loaded without
unpickling); ``hhamr convert-run`` does not apply to a bare zip. *Our choice*: the same opt-in
as old-format run folders, rather than a partial safe reader of SB3's zip format.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import numpy as np

from policies.base import Controller, ControllerInputError

__all__ = ["SB3ModelController", "UntrustedModelError"]

_ALGOS = ("PPO", "A2C", "SAC", "TD3", "DDPG")


class UntrustedModelError(ControllerInputError):
    """A Stable-Baselines3 file was named without ``trust=True``."""


def _refuse(path: Path, what: str) -> UntrustedModelError:
    return UntrustedModelError(
        f"{path}: loading a Stable-Baselines3 {what} unpickles it, which can run any code the "
        "file carries (docs/security.md), so it is loaded only when you say you trust it: "
        f"`hhamr eval --trust-run-folder --controllers sb3:{path}` or `sb3:{path},trust=true`; "
        f"`hhamr run --controller sb3 --controller-arg model={path} --controller-arg trust=true`"
    )


def _load_model(path: Path) -> Any:
    import stable_baselines3 as sb3

    errors = []
    for algo in _ALGOS:
        try:
            return getattr(sb3, algo).load(str(path), device="cpu")
        except Exception as exc:  # the zip names its policy class; a wrong algo fails to load
            errors.append(f"{algo}: {type(exc).__name__}")
    raise ControllerInputError(
        f"{path}: not a Stable-Baselines3 model of {', '.join(_ALGOS)} ({'; '.join(errors)})"
    )


class SB3ModelController(Controller):
    """Every robot driven by a plain SB3 model (see the module docstring).

    Args:
        scenario: The scenario (object, preset name or YAML path).
        n_envs: Envs in the batch.
        model: The model's ``.zip`` (``model.save``).
        vecnormalize: SB3's ``VecNormalize`` file, or None.
        trust: Load the files with SB3's pickle-based loaders (required; see above).

    Raises:
        ControllerInputError: For a missing file, no ``trust``, or a model whose observation
            or action space does not fit the scenario.

    """

    name = "sb3"

    def __init__(
        self,
        scenario: Any,
        n_envs: int = 1,
        model: str | Path | None = None,
        vecnormalize: str | Path | None = None,
        trust: bool = False,
    ) -> None:
        from hhamr_env import load_scenario

        sc = scenario if not isinstance(scenario, str | Path) else load_scenario(scenario)
        super().__init__(sc, n_envs)
        if not model:
            raise ControllerInputError(
                "controller 'sb3' needs model=PATH.zip (a Stable-Baselines3 model.save file)"
            )
        files = [("model", Path(model))] + (
            [("VecNormalize file", Path(vecnormalize))] if vecnormalize else []
        )
        for what, path in files:
            if not path.is_file():
                raise ControllerInputError(f"controller 'sb3': {what} {str(path)!r} not found")
            if not trust:
                raise _refuse(path, what)
        self.model = _load_model(Path(model))
        self.normalizer: Any = None
        if vecnormalize:
            with Path(vecnormalize).open("rb") as fh:
                self.normalizer = pickle.load(fh)  # trusted above
        space = self.model.observation_space
        if tuple(space.shape or ()) != (self.obs_dim,):
            raise ControllerInputError(
                f"{model}: the model observes shape {space.shape}, but a robot of scenario "
                f"{sc.name!r} observes ({self.obs_dim},) (WarehouseVecEnv's robot-slot "
                f"observation); train it on hhamr_env.WarehouseVecEnv({sc.name!r}, ...)"
            )
        if tuple(self.model.action_space.shape or ()) != (3,):
            raise ControllerInputError(
                f"{model}: the model's actions have shape {self.model.action_space.shape}; "
                "the warehouse robots take (3,) (linear velocity, angular velocity, grip)"
            )

    def reset(self, obs, infos=None, *, seed=None, start_pose=None):  # type: ignore[no-untyped-def]
        """Check the inputs (the model keeps no state between episodes)."""
        self.batch_obs(obs, "reset")
        self.start_pose_from(infos, start_pose)

    def reset_envs(self, mask, obs, start_pose=None):  # type: ignore[no-untyped-def]
        """Nothing to reset."""

    def act(self, obs):  # type: ignore[no-untyped-def]
        """Return the model's deterministic actions for every robot."""
        x = self.batch_obs(obs)
        flat = x.reshape(-1, self.obs_dim)
        if self.normalizer is not None:
            flat = np.asarray(self.normalizer.normalize_obs(flat), dtype=np.float32)
        a, _ = self.model.predict(flat, deterministic=True)
        out = np.clip(np.asarray(a, dtype=np.float32), -1.0, 1.0).reshape(*x.shape[:2], 3)
        return self.unbatch_actions(out, obs)
