"""Gymnasium's standard wrappers on the warehouse views; where baseline teammates live."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
import pytest

import hhamr_env  # noqa: F401  (registers hhamr/WarehouseSingle-v0)
from hhamr_env.gym_env import BASELINE_TEAMMATES


def test_baseline_teammates_point_to_single_robot_v0() -> None:
    with pytest.raises(ValueError) as err:
        gymnasium.make("hhamr/WarehouseSingle-v0", scenario="tiny", teammate_policy="baseline")
    assert str(err.value) == BASELINE_TEAMMATES
    assert "gymnasium.make('hhamr/SingleRobot-v0'" in BASELINE_TEAMMATES


def test_record_video_writes_an_episode(tmp_path: Path) -> None:
    pytest.importorskip("moviepy", reason="RecordVideo needs the video extra: .[video]")
    env = gymnasium.make(
        "hhamr/WarehouseSingle-v0", scenario="tiny", render_mode="rgb_array", max_cycles=20
    )
    folder = tmp_path / "videos"
    env = gymnasium.wrappers.RecordVideo(env, str(folder), episode_trigger=lambda e: True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(np.zeros(3, np.float32))
        done = terminated or truncated
    env.close()
    videos = list(folder.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000
