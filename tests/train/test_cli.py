"""The ``hhamr run`` command, through typer's CliRunner."""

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


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--scenario", "nope"], "unknown scenario 'nope'"),
        (["--controller", "nope"], "unknown controller 'nope'"),
        (["--set", "n_robots"], "KEY=VALUE"),
        (["--set", "battery.nope=3"], "nope"),
        (["--migrate", "avoid"], "BEHAVIOUR=module:Class@TIME"),
        (["--migrate", "avoid=hhamr_arch.basic_behaviours:Wander@soon"], "not a number of seconds"),
        (["--migrate", "avoid=collections:Nope@3"], "has no attribute 'Nope'"),
        (
            ["--migrate", "avoid=hhamr_arch.basic_behaviours:Wander@1"],
            "does not support behaviour migration",
        ),
        (["--migrate", "avoid=hhamr_arch.basic_behaviours:Wander@3"], "not before the episode end"),
        (["--video", "x.avi"], "must end in .mp4 or .gif"),
    ],
)
def test_bad_arguments_exit_2_and_keep_files(args: list[str], message: str, tmp_path: Path) -> None:
    out = tmp_path / "f.json"
    out.write_text("previous results")
    base = ["--scenario", "tiny", "--controller", "random", "--max-cycles", "20"]
    res = invoke(*base, *args, "--json", str(out), "--no-progress")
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
