"""Train configs and eval presets: the one YAML loader, and finite numbers only."""

from __future__ import annotations

from pathlib import Path

import pytest

from hhamr_arch.util.shipped import shipped_path
from train.eval import EvalConfigError, load_preset
from train.train import TrainConfigError, load_train_config


def _train_text() -> str:
    return (shipped_path("train") / "tiny-motivation.yaml").read_text()


def test_train_config_duplicate_key_is_refused_with_line(tmp_path: Path) -> None:
    p = tmp_path / "t.yaml"
    p.write_text(_train_text() + "\nkind: tactic\n")
    with pytest.raises(TrainConfigError) as info:
        load_train_config(p)
    text = str(info.value)
    assert text.startswith(f"{p}: line ") and "found duplicate key 'kind' (first at line" in text


def test_train_config_refuses_non_finite_numbers(tmp_path: Path) -> None:
    load_train_config(shipped_path("train") / "tiny-motivation.yaml")  # the shipped one is fine
    p = tmp_path / "t.yaml"
    text = _train_text()
    assert "\nseed: " in text
    p.write_text(text.replace("\nseed: ", "\nseed: .nan #", 1))
    with pytest.raises(TrainConfigError, match=r"seed: nan is not a finite number"):
        load_train_config(p)


def test_train_schema_refuses_inf_from_python() -> None:
    from train.train import TrainConfig

    cfg = load_train_config(shipped_path("train") / "tiny-motivation.yaml")
    data = cfg.model_dump()
    section = next(
        k
        for k, v in data.items()
        if isinstance(v, dict) and any(isinstance(x, float) for x in v.values())
    )
    key = next(k for k, x in data[section].items() if isinstance(x, float))
    data[section][key] = float("inf")
    with pytest.raises(ValueError, match="finite number"):
        TrainConfig.model_validate(data)


def test_eval_preset_duplicate_key_and_non_finite(tmp_path: Path) -> None:
    shipped = shipped_path("eval") / "ablations.yaml"
    load_preset(shipped)
    p = tmp_path / "e.yaml"
    p.write_text(shipped.read_text() + "\ncontrollers: []\n")
    with pytest.raises(EvalConfigError, match=r"found duplicate key 'controllers'") as info:
        load_preset(p)
    assert str(info.value).startswith(f"{p}: line ")
    assert "\nminutes: 30\n" in shipped.read_text()
    p.write_text(shipped.read_text().replace("\nminutes: 30\n", "\nminutes: .inf\n"))
    with pytest.raises(EvalConfigError, match=r"minutes: inf is not a finite number"):
        load_preset(p)
