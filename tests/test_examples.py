"""Every script under examples/ runs on `tiny` and does what its docstring says."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _run(script: str, *args: str, timeout: float = 600) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc.stdout


def test_every_example_is_short_and_tested() -> None:
    scripts = sorted(p.relative_to(EXAMPLES).as_posix() for p in EXAMPLES.rglob("*.py"))
    tested = re.findall(r'_run\(\s*"([^"]+)"', Path(__file__).read_text(encoding="utf-8"))
    helpers = {"custom_behaviour/slow_near_obstacles.py"}  # imported by a tested example
    assert set(scripts) == set(tested) | helpers
    for s in scripts:
        code = [
            line
            for line in (EXAMPLES / s).read_text(encoding="utf-8").splitlines()
            if line.strip() and not line.strip().startswith("#")
        ]
        assert len(code) <= 45, (s, len(code))


def test_pettingzoo_baseline_delivers() -> None:
    out = _run("pettingzoo_baseline.py", "tiny", "300")
    n = int(re.search(r"tiny: (\d+) deliveries in 300 steps", out).group(1))  # type: ignore[union-attr]
    assert n >= 1  # seed 0: the first delivery at step 251


def test_custom_behaviour_from_yaml_runs_and_is_used() -> None:
    out = _run("custom_behaviour/run.py")
    assert "slow" in re.search(r"behaviours: (.*)", out).group(1).split(", ")  # type: ignore[union-attr]
    peak = float(re.search(r"peak 'slow' motivation ([0-9.]+)", out).group(1))  # type: ignore[union-attr]
    assert peak > 0.0  # it ran, inside go_to_dock, near the pillar or the dock


def test_new_scenario_is_validated_and_runs(tmp_path: Path) -> None:
    path = tmp_path / "wide.yaml"
    out = _run("new_scenario.py", str(path))
    assert "refused:" in out and "battery.capacity" in out
    assert f"{path}: 3 robots" in out
    assert "pillar2" in path.read_text(encoding="utf-8")


@pytest.mark.slow
def test_sb3_ppo_trains_and_is_evaluated_by_hhamr_eval(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    out = _run("sb3_ppo.py", "1024", str(tmp_path))
    assert (tmp_path / "ppo_tiny.zip").is_file()
    report = (tmp_path / "eval" / "report.md").read_text(encoding="utf-8")
    assert "`ppo`" in report or "| ppo" in report, report[:2000]
    assert "# Evaluation on `tiny`" in out
