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


def test_run_folder_controller_config_writes_every_field(tmp_path: Path) -> None:
    """Defaults are written out, so a later version's other defaults cannot change the run."""
    import yaml

    from hhamr_arch.coordination import ASSIGNERS, load_coordination_config
    from hhamr_arch.modules.localisation.config import LOCALISERS
    from policies.baseline.controller import (
        BaselineConfig,
        load_baseline_config,
        resolved_baseline_document,
    )

    cfg = TrainConfig.model_validate({"kind": "motivation", "n_timesteps": 64})
    _copy_controller_config(cfg, tmp_path / "controller")
    copy = tmp_path / "controller" / "baseline.yaml"
    doc = yaml.safe_load(copy.read_text(encoding="utf-8"))
    assert set(doc) == set(BaselineConfig.model_fields)
    method = doc["localisation"]["method"]
    assert set(doc["localisation"]) == set(LOCALISERS.get(method).config_type.model_fields)
    co_file = tmp_path / "controller" / doc["coordination"]
    co = yaml.safe_load(co_file.read_text(encoding="utf-8"))
    params_model = ASSIGNERS.get(co["assignment"]["assigner"]).params_model
    assert set(co["assignment"]["params"]) == set(params_model.model_fields)
    assert "decision_period_s" in co["assignment"] and "communication" in co
    # the copy builds the controller the shipped config builds
    shipped, folder = load_baseline_config()
    copied, copied_folder = load_baseline_config(copy)
    a, b = resolved_baseline_document(shipped), resolved_baseline_document(copied)
    assert {k: v for k, v in a.items() if k not in ("behaviours", "coordination")} == {
        k: v for k, v in b.items() if k not in ("behaviours", "coordination")
    }
    src_co = load_coordination_config(folder / shipped.coordination)
    copy_co = load_coordination_config(copied_folder / copied.coordination)
    assert copy_co.model_dump(exclude={"assignment"}) == src_co.model_dump(exclude={"assignment"})
    assert copy_co.assigner_params() == src_co.assigner_params()
    BaselineController("factory-4", 1, config=copy)
