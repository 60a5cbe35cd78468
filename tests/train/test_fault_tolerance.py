"""train.fault_tolerance: fault injection (noise, loss, a failed robot) and its table."""

from __future__ import annotations

import json

import pytest

from train import fault_tolerance as ft


def test_noise_overrides_multiply_every_sensor_std() -> None:
    o = ft.noise_overrides("factory-4", 3.0)
    # factory-4: trans 0.05, rot 0.05, rot/m 0.02, range 0.02 + 0.01/m, bearing 2 deg
    assert o["sensors.odometry.trans_noise"] == pytest.approx(0.15)
    assert o["sensors.odometry.rot_noise"] == pytest.approx(0.15)
    assert o["sensors.odometry.rot_per_metre_noise"] == pytest.approx(0.06)
    assert o["sensors.landmarks.range_noise_std"] == pytest.approx(0.06)
    assert o["sensors.landmarks.range_noise_per_metre"] == pytest.approx(0.03)
    assert o["sensors.landmarks.bearing_noise_std_deg"] == pytest.approx(6.0)
    assert ft.noise_overrides("factory-4", 1.0) == {}


def test_short_fault_run_with_loss_noise_and_a_failed_robot_has_no_run_out() -> None:
    # tiny hall, a 6-unit battery (about 0.5 % per second: the robots must charge within the
    # two minutes), 3x sensor noise, 30 % message loss, robot 0 fails at half time
    r = ft.run_condition(
        "all",
        "noise-aware",
        scenario="tiny",
        episodes=1,
        minutes=2.0,
        overrides={"battery.capacity": 6.0},
    )
    assert r.killed_at_s and 60.0 <= r.killed_at_s[0] < 120.0
    assert r.battery_outs == [0]
    assert 0.0 < r.lowest_battery[0] < 0.45  # the battery criterion had to send robots to charge


def test_unknown_condition_and_variant_are_refused() -> None:
    with pytest.raises(ValueError, match="unknown condition 'flood'"):
        ft.run_condition("flood", "noise-aware")
    with pytest.raises(ValueError, match="unknown variant 'magic'"):
        ft.run_condition("default", "magic", scenario="tiny", episodes=1, minutes=0.01)


def test_main_writes_the_table_json_and_csv(tmp_path, capsys) -> None:
    out = tmp_path / "ft"
    argv = ["--scenario", "tiny", "--episodes", "2", "--minutes", "0.05"]
    argv += ["--conditions", "loss-30", "--variants", "noise-aware", "--out", str(out)]
    ft.main(argv)
    md = (out / "fault-tolerance.md").read_text()
    assert "| loss-30 | noise-aware |" in md
    assert "python -m train.fault_tolerance --scenario tiny" in md
    data = json.loads((out / "fault-tolerance.json").read_text())
    assert data["summary"][0]["episodes"] == 2
    assert len(data["results"][0]["deliveries_per_hour"]) == 2
    assert (out / "fault-tolerance.csv").read_text().startswith("condition,variant,")
    assert "written to" in capsys.readouterr().out


def test_main_refuses_bad_arguments(tmp_path) -> None:
    with pytest.raises(SystemExit):
        ft.main(["--episodes", "0", "--out", str(tmp_path)])
    with pytest.raises(SystemExit):
        ft.main(["--minutes", "nan", "--out", str(tmp_path)])


# ---- hhamr run --kill-robot ROBOT@SECONDS


def test_parse_kill() -> None:
    from train.run import RobotFailure, RunConfigError, parse_kill

    assert parse_kill("0@1800") == RobotFailure(0, 1800.0)
    assert str(parse_kill(" 2@7.5")) == "2@7.5"
    for bad in ("0", "x@5", "-1@5", "0@", "0@soon", "0@-3", "0@inf"):
        with pytest.raises(RunConfigError, match=r"ROBOT@SECONDS|number of seconds"):
            parse_kill(bad)


def test_run_episodes_kills_the_robot_at_the_given_time() -> None:
    from policies.baseline import BaselineController
    from train.run import RunConfigError, run_episodes

    calls: list[tuple[int, list[bool]]] = []
    acts = [0]

    class Recording(BaselineController):
        def act(self, obs, **kw):  # type: ignore[no-untyped-def]
            acts[0] += 1
            return super().act(obs, **kw)

        def disable_robots(self, mask):  # type: ignore[no-untyped-def]
            calls.append((acts[0], mask[0].tolist()))
            super().disable_robots(mask)

    run_episodes("tiny", Recording, max_cycles=40, kills=["1@2.0"], progress=False)
    assert len(calls) == 1
    # applied before the control step of t = 2.0 s (dt 0.1): after the 20 steps 0 ... 1.9 s
    assert calls[0] == (20, [False, True])
    with pytest.raises(RunConfigError, match="robot 5 out of range; the scenario has 2 robots"):
        run_episodes("tiny", max_cycles=40, kills=["5@1"], progress=False)
    with pytest.raises(RunConfigError, match="not before the episode end"):
        run_episodes("tiny", max_cycles=40, kills=["0@4"], progress=False)
