"""A run folder holds a controller config that extends another as one merged, complete copy."""

from __future__ import annotations

from pathlib import Path

from hhamr_arch.config import allow_imports
from policies.baseline import BaselineController
from train.train import TrainConfig, _copy_controller_config

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "custom_behaviour" / "controller.yaml"


def test_extending_controller_config_is_copied_merged(tmp_path: Path) -> None:
    doc = {"kind": "motivation", "n_timesteps": 64, "controller": {"config": str(EXAMPLE)}}
    cfg = TrainConfig.model_validate(doc)
    _copy_controller_config(cfg, tmp_path / "controller")
    copy = tmp_path / "controller" / "baseline.yaml"
    text = (tmp_path / "controller" / "behaviours.yaml").read_text(encoding="utf-8")
    assert "\nextends:" not in text and "slow_near_obstacles.py" in text
    assert (tmp_path / "controller" / "files" / "coordination-paper.yaml").is_file()
    allow_imports("slow_near_obstacles")
    ctrl = BaselineController("tiny", 1, config=copy)
    assert "slow" in ctrl.behaviour_names
    assert ctrl.system.behaviours[ctrl.system.behaviour_index["avoid"]].params.safe_distance == 0.3
