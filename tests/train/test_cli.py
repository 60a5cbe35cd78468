"""The ``hhamr`` commands through typer's CliRunner: ``run``, and every command's bad input."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from train.cli import app

runner = CliRunner()


def invoke(*args: str):  # type: ignore[no-untyped-def]
    return runner.invoke(app, ["run", *args], terminal_width=200, env={"COLUMNS": "200"})


def flat(text: str) -> str:
    """The output with rich's panel borders and line wrapping removed."""
    return " ".join(re.sub(r"[│╭╮╰╯─]", " ", text).split())


def strict_json(path: Path) -> dict:  # type: ignore[type-arg]
    def refuse(c: str) -> None:
        raise AssertionError(f"not strict JSON: {c}")

    return json.loads(path.read_text(), parse_constant=refuse)


def test_run_writes_json_and_prints_table(tmp_path: Path) -> None:
    out = tmp_path / "f.json"
    res = invoke(
        "--scenario", "tiny", "--controller", "random", "--episodes", "2", "--json", str(out),
        "--max-cycles", "50", "--seed", "4",
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    doc = strict_json(out)
    assert [e["episode"] for e in doc["episodes"]] == [0, 1]
    assert [e["seed"] for e in doc["episodes"]] == [4, 5]
    assert all(e["steps"] == 50 for e in doc["episodes"])
    assert doc["settings"]["controller"] == "random" and doc["settings"]["scenario"] == "tiny"
    assert doc["summary"]["steps"]["mean"] == 50
    assert "mean ± std" in res.output and "metrics written to" in res.output


def test_run_set_overrides_the_scenario(tmp_path: Path) -> None:
    out = tmp_path / "f.json"
    res = invoke(
        "--scenario", "tiny", "--controller", "idle", "--max-cycles", "20", "--no-progress",
        "--set", "n_robots=3", "--set", "control.dt=0.2", "--json", str(out),
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    doc = strict_json(out)
    # 20 steps of 0.2 s = 4 s simulated
    assert doc["episodes"][0]["sim_seconds"] == pytest.approx(4.0)
    assert doc["settings"]["overrides"] == {"n_robots": 3, "control.dt": 0.2}


#: What each command gets before the bad arguments: a tiny scenario, outputs into ``tmp_path``.
BASE_ARGS: dict[str, list[str]] = {
    "run": ["--scenario", "tiny", "--controller", "random", "--max-cycles", "20", "--json"],
    "eval": ["--scenario", "tiny", "--no-progress", "--out"],
    "claims": ["--scenario", "tiny", "--json"],
}

BAD_ARGUMENTS: list[tuple[str, list[str], str]] = [
    ("run", ["--scenario", "nope"], "unknown scenario 'nope'"),
    ("run", ["--controller", "nope"], "unknown controller 'nope'"),
    ("run", ["--set", "n_robots"], "KEY=VALUE"),
    ("run", ["--set", "battery.nope=3"], "nope"),
    ("run", ["--migrate", "avoid"], "BEHAVIOUR=module:Class@TIME"),
    ("run", ["--migrate", "avoid=hhamr_arch.basic_behaviours:Wander@soon"], "not a number of"),
    ("run", ["--migrate", "avoid=collections:Nope@3"], "has no attribute 'Nope'"),
    (
        "run",
        ["--migrate", "avoid=hhamr_arch.basic_behaviours:Wander@1"],
        "does not support behaviour migration",
    ),
    ("run", ["--migrate", "avoid=hhamr_arch.basic_behaviours:Wander@3"], "not before the episode"),
    ("run", ["--video", "x.avi"], "must end in .mp4 or .gif"),
    ("eval", ["--controllers", "nope"], "unknown controller 'nope'"),
    ("eval", ["--controllers", "baseline:fatigue=perhaps"], "fatigue: expected true, false or"),
    ("eval", ["--controllers", "runs/x/"], "run folder 'runs/x' does not exist"),
    ("eval", ["--preset", "missing.yaml"], "eval preset file 'missing.yaml' does not exist"),
    ("eval", ["--controllers", "idle", "--set", "novalue"], "must look like KEY=VALUE"),
    ("eval", ["--controllers", "idle", "--seeds", "many"], "Input should be a valid integer"),
    ("claims", ["--seeds", "0"], "Invalid value for '--seeds': Input should be greater than or"),
    ("claims", ["--seeds", "-2"], "Invalid value for '--seeds': Input should be greater than or"),
    ("claims", ["--seeds", "1.5"], "Invalid value for '--seeds': Input should be a valid integer"),
    ("claims", ["--seed", "-1"], "Invalid value for '--seed': Input should be greater than or"),
    ("claims", ["--minutes", "0"], "'--minutes': must be a finite number of minutes > 0, got 0.0"),
    ("claims", ["--minutes", "inf"], "'--minutes': must be a finite number of minutes > 0, got"),
    ("claims", ["--minutes", "0.0001"], "--minutes: 0.0001 min is less than one control step"),
    ("claims", ["--scenario", "nope"], "--scenario/--set: unknown scenario 'nope'"),
    ("claims", ["--set", "n_robots"], "--set: scenario override 'n_robots' must look like"),
    ("claims", ["--conditions", "nope"], "invalid choice 'nope' (choose from baseline, no-"),
]


@pytest.mark.parametrize(("command", "args", "message"), BAD_ARGUMENTS)
def test_bad_arguments_exit_2_and_keep_files(
    command: str, args: list[str], message: str, tmp_path: Path
) -> None:
    """A bad argument is a usage error (exit 2, one message, no traceback); nothing is written."""
    out = tmp_path / "f.json"
    out.write_text("previous results")
    target = out if command != "eval" else tmp_path / "eval"
    res = runner.invoke(
        app,
        [command, *BASE_ARGS[command], str(target), *args],
        terminal_width=200,
        env={"COLUMNS": "200"},
    )
    assert res.exit_code == 2, res.output
    assert message in flat(res.output)
    assert "Traceback" not in res.output
    assert out.read_text() == "previous results"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.json"]


def test_run_video_writes_a_readable_file(tmp_path: Path) -> None:
    import imageio.v3 as iio

    import hhamr_env.render  # noqa: F401  (our own module: missing is an error, not a skip)

    video = tmp_path / "ep.mp4"
    res = invoke(
        "--scenario", "tiny", "--controller", "random", "--max-cycles", "30", "--no-progress",
        "--video", str(video), "--video-fps", "10", "--video-speed", "2",
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    frames = iio.imread(video, index=None)
    # 30 steps of 0.1 s at 2x speed and 10 fps: a frame every 2 steps, 0, 2, ..., 30 = 16
    assert frames.shape[0] == 16 and frames.ndim == 4
    assert "video of episode 0" in res.output
