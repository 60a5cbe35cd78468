"""A new user's first hour, closing check: help is plain text; ``hhamr train --config NAME``
takes the kind from the config (or the resumed run)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import typer
import yaml
from typer.testing import CliRunner

from train.cli import _train_kind_of, app
from train.train import TrainConfigError, resolve_config_path

runner = CliRunner()


def _commands(group: Any, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    out = [prefix]
    for name, cmd in group.commands.items():
        out += _commands(cmd, (*prefix, name)) if hasattr(cmd, "commands") else [(*prefix, name)]
    return out


def test_no_help_text_carries_markup() -> None:
    """Backticks are markup (reStructuredText's interpreted text, Markdown's code) too."""
    paths = _commands(typer.main.get_command(app))
    paths += [("train", kind) for kind in ("motivation", "tactic", "end-to-end")]
    for path in paths:
        res = runner.invoke(app, [*path, "--help"], terminal_width=120)
        assert res.exit_code == 0, (path, res.output)
        assert "`" not in res.stdout, (path, [ln for ln in res.stdout.splitlines() if "`" in ln])


def test_kind_comes_from_the_config() -> None:
    assert _train_kind_of(Path("tiny-motivation"), None) == "motivation"
    assert _train_kind_of(Path("tiny-dense-end-to-end"), None) == "end-to-end"
    assert _train_kind_of(Path("tiny-tactic"), None) == "tactic"


def test_a_config_without_kind_asks_for_it(tmp_path: Path) -> None:
    doc = yaml.safe_load(resolve_config_path("tiny-motivation").read_text(encoding="utf-8"))
    del doc["kind"]
    cfg = tmp_path / "nokind.yaml"
    cfg.write_text(yaml.safe_dump(doc), encoding="utf-8")
    with pytest.raises(TrainConfigError, match=r"nokind\.yaml: the config names no kind"):
        _train_kind_of(cfg, None)
    res = runner.invoke(app, ["train", "--config", str(cfg)], terminal_width=200)
    assert res.exit_code == 2
    assert "names no kind" in res.stderr and "hhamr train KIND --config" in res.stderr


def test_neither_kind_nor_config_is_a_usage_error() -> None:
    res = runner.invoke(app, ["train"], terminal_width=200)
    assert res.exit_code == 2
    assert "give what to learn (motivation, tactic, end-to-end, fusion)" in res.stderr


def test_a_resumed_run_without_config_names_its_kind(tmp_path: Path) -> None:
    res = runner.invoke(app, ["train", "--resume", str(tmp_path / "nope")], terminal_width=200)
    assert res.exit_code == 2
    assert "--resume:" in res.stderr


def test_train_without_kind_trains_the_configs_kind(tmp_path: Path) -> None:
    args = ["train", "--config", "tiny-end-to-end", "--out", str(tmp_path), "--no-progress"]
    res = runner.invoke(app, args, terminal_width=200)
    assert res.exit_code == 0, res.output
    assert res.stdout.startswith("trained end-to-end (PPO) for 32 steps")
    run = str(tmp_path / "tiny-end-to-end-s0")
    res = runner.invoke(app, ["train", "--resume", run, "--timesteps", "32", "--no-progress"])
    assert res.exit_code == 0, res.output
    assert res.stdout.startswith("trained end-to-end (PPO) for 64 steps"), res.stdout


def test_learning_preset_rows_are_the_shipped_run_s() -> None:
    """docs/learning.md's tiny-dense rows are the shipped curve's, which is the run folder's."""
    import csv
    import re

    import numpy as np

    root = Path(__file__).resolve().parents[2]
    results = root / "docs" / "results" / "tiny-dense"
    text = (root / "docs" / "learning.md").read_text(encoding="utf-8")
    section = text[text.index("## A preset that learns from scratch") :]
    rows = re.findall(r"^\| (\d+) (k|M) \| ([0-9.]+) ± ([0-9.]+) \| (−?[0-9.]+) \|$", section, re.M)
    assert len(rows) >= 2 and {r[0] + r[1] for r in rows} >= {"50k", "1M"}
    with (results / "curve.csv").open(encoding="utf-8") as fh:
        curve = list(csv.DictReader(fh))
    evals = {int(r["timesteps"]): r for r in curve if r["eval_mean"]}
    ev = np.load(results / "run" / "evaluations.npz")
    for num, unit, mean, std, train_ret in rows:
        t = int(num) * (1000 if unit == "k" else 1_000_000)
        assert f"{float(evals[t]['eval_mean']):.2f}" == mean, t
        assert f"{float(evals[t]['eval_std']):.2f}" == std, t
        i = int(np.flatnonzero(ev["timesteps"] == t)[0])
        assert f"{ev['results'][i].mean():.2f}" == mean, t
        before = [r for r in curve if r["train_ep_rew_mean"] and int(r["timesteps"]) < t]
        assert f"{float(before[-1]['train_ep_rew_mean']):.2f}" == train_ret.replace("−", "-"), t
    short = np.load(results / "short-50k" / "evaluations.npz")
    assert f"{short['results'][-1].mean():.2f} ± {short['results'][-1].std():.2f}" in section
    assert f"at {int(short['timesteps'][-1]):,} steps" in section
    assert not re.search(r"\b[A-Z0-9]+_[A-Z0-9_]+\b|TODO", section)  # no placeholder left
