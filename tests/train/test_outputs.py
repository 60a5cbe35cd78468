"""Output safety: outputs checked first, atomic files, Ctrl-C keeps what finished, verbatim text."""

from __future__ import annotations

import io
import json
import os
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from train.outputs import (
    EXIT_INTERRUPTED,
    OutputError,
    atomic_path,
    check_output_dir,
    check_output_file,
    print_error,
    print_text,
    savefig_atomic,
    watch_interrupts,
    write_csv_atomic,
    write_json_atomic,
    write_yaml_atomic,
)

runner = CliRunner()

#: Text that rich markup, emoji codes or highlighting would change.
TRICKY = "point [x, y] lies outside the hall; missions: '[', but got ':'; [bold]not bold[/bold] :x:"


def flat(text: str) -> str:
    return " ".join(re.sub(r"[│╭╮╰╯─]", " ", text).split())


def invoke(*args: str) -> Any:
    return runner.invoke(app(), list(args), terminal_width=200, env={"COLUMNS": "200"})


def app() -> Any:
    from train.cli import app

    return app


def listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


# ---------------------------------------------------------------------------------------------
# checks


def test_a_file_under_a_regular_file_is_refused(tmp_path: Path) -> None:
    blocker = tmp_path / "results"
    blocker.write_text("keep me")
    expected = (
        r"^--json .*results/sub/m\.json: cannot write in .*: .*results is a file, not a folder; "
    )
    with pytest.raises(OutputError, match=expected + "choose a writable path$"):
        check_output_file(blocker / "sub" / "m.json", "--json")
    with pytest.raises(OutputError, match=r"--trace .*is a file, not a folder"):
        check_output_dir(blocker, "--trace")
    assert blocker.read_text() == "keep me"
    assert listing(tmp_path) == ["results"]


def test_a_folder_where_a_file_is_expected_is_refused(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match=r"--video .*: is a folder, not a file; give a file name"):
        check_output_file(tmp_path, "--video")
    with pytest.raises(OutputError, match=r"must end in \.mp4 or \.gif"):
        check_output_file(tmp_path / "v.avi", "--video", suffixes=(".mp4", ".gif"))


def test_missing_folders_are_probed_and_not_left_behind(tmp_path: Path) -> None:
    assert check_output_file(tmp_path / "a" / "b" / "m.json", "--json").name == "m.json"
    assert check_output_dir(tmp_path / "c" / "d", "--out") == tmp_path / "c" / "d"
    assert listing(tmp_path) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes through permission bits")
def test_read_only_folder_and_file(tmp_path: Path) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    (ro / "old.json").write_text("{}")
    os.chmod(ro / "old.json", 0o444)
    os.chmod(ro, 0o555)
    try:
        with pytest.raises(OutputError, match="Permission denied; choose a writable path"):
            check_output_file(ro / "new.json", "--json")
        with pytest.raises(OutputError, match="read-only"):
            check_output_file(ro / "old.json", "--json")
    finally:
        os.chmod(ro, 0o755)


# ---------------------------------------------------------------------------------------------
# atomic writers


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_atomic_path_keeps_the_old_file(tmp_path: Path, exc: BaseException) -> None:
    target = tmp_path / "m.json"
    target.write_text("old")
    with pytest.raises(type(exc)), atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".json"
        tmp.write_text("half")
        raise exc
    assert target.read_text() == "old"
    assert listing(tmp_path) == ["m.json"]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes")
def test_special_files_are_written_in_place(tmp_path: Path) -> None:
    """A pipe (like /dev/null or /dev/stdout) is written into, never renamed over."""
    import threading

    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    got: list[str] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_text()))
    reader.start()
    assert check_output_file(fifo, "--json") == fifo
    write_json_atomic(fifo, {"a": 1})
    reader.join(timeout=10)
    assert json.loads(got[0]) == {"a": 1}
    assert not fifo.is_file() and fifo.exists()  # still the pipe
    assert listing(tmp_path) == ["pipe.json"]


def test_writers_replace_whole_files(tmp_path: Path) -> None:
    p = write_json_atomic(tmp_path / "a.json", {"x": [1, 2]})
    assert json.loads(p.read_text()) == {"x": [1, 2]}
    with pytest.raises(ValueError, match="Out of range float"):  # strict JSON: old file kept
        write_json_atomic(p, {"x": float("nan")})
    assert json.loads(p.read_text()) == {"x": [1, 2]}
    c = write_csv_atomic(tmp_path / "r.csv", [{"a": 1, "b": "x"}, {"a": 2}], ["a", "b"])
    assert c.read_text() == "a,b\n1,x\n2,\n"
    y = write_yaml_atomic(tmp_path / "c.yaml", {"b": 1, "a": [1]})
    assert y.read_text() == "b: 1\na:\n- 1\n"
    assert listing(tmp_path) == ["a.json", "c.yaml", "r.csv"]


def test_savefig_atomic_writes_a_complete_png(tmp_path: Path) -> None:
    from matplotlib.figure import Figure
    from PIL import Image

    fig = Figure(figsize=(2, 2))
    fig.add_subplot().plot([0, 1], [1, 0])
    p = savefig_atomic(fig, tmp_path / "f.png", dpi=50)
    with Image.open(p) as im:
        im.load()
        assert im.size == (100, 100)

    class Broken:
        def savefig(self, path: Path, **kw: Any) -> None:
            Path(path).write_bytes(b"\x89PNG half")
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        savefig_atomic(Broken(), p)
    with Image.open(p) as im:
        im.load()
    assert listing(tmp_path) == ["f.png"]


def test_trace_save_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from hhamr_arch.demo import run_demo
    from hhamr_arch.trace import Trace, TraceData

    trace = Trace(robots=[(0, 0)])
    run_demo(n_envs=1, seed=0, duration=1.0, trace=trace)
    path = trace.save(tmp_path / "t")  # the suffix is added before the write
    assert path.name == "t.npz" and TraceData.load(path).n_ticks > 0
    before = path.read_bytes()

    def half(file: Any, **arrays: Any) -> None:
        Path(file).write_bytes(b"PK\x03\x04 truncated")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez_compressed", half)
    with pytest.raises(KeyboardInterrupt):
        trace.save(path)
    assert path.read_bytes() == before
    assert listing(tmp_path) == ["t.npz"]


def test_video_is_atomic(tmp_path: Path) -> None:
    import imageio  # noqa: F401  (a core dependency: missing is an error, not a skip)

    from hhamr_env.render.video import record_video

    target = tmp_path / "v.gif"
    target.write_bytes(b"old video")

    def frames() -> Any:
        for _ in range(3):
            yield np.zeros((8, 8, 3), dtype=np.uint8)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        record_video(frames(), target, fps=5)
    assert target.read_bytes() == b"old video"
    assert listing(tmp_path) == ["v.gif"]


def test_watch_interrupts_notes_a_sigint() -> None:
    import signal

    # Python's own Ctrl-C handler, whatever the parent process set (nohup ignores SIGINT)
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with watch_interrupts() as w, pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(1000):  # the handler runs between bytecodes
                pass
        assert w.hit and w.interrupted(RuntimeError("broken pipe"))
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, inherited)


# ---------------------------------------------------------------------------------------------
# verbatim messages


def test_print_helpers_are_verbatim() -> None:
    from rich.console import Console

    buf = io.StringIO()
    console = Console(file=buf, width=300, force_terminal=True, color_system="truecolor")
    print_error(console, TRICKY)
    print_text(console, TRICKY)
    plain = re.sub(r"\x1b\[[0-9;]*m", "", buf.getvalue())
    assert plain == f"error: {TRICKY}\n{TRICKY}\n"


def test_progress_labels_are_verbatim(capsys: pytest.CaptureFixture[str]) -> None:
    from train.run import StepProgress

    bar = StepProgress(True, 10, "x[/y] [bold]z")  # a controller label; "[/y]" alone would crash
    bar.advance(10)
    bar.close()
    assert "x[/y] [bold]z" in capsys.readouterr().err  # progress draws on stderr


def test_run_errors_are_printed_verbatim(monkeypatch: pytest.MonkeyPatch) -> None:
    import train.run as runner

    def refuse(**kw: Any) -> Any:
        raise runner.RunConfigError(TRICKY)

    monkeypatch.setattr(runner, "run_episodes", refuse)
    res = invoke("run", "--scenario", "tiny", "--controller", "random")
    assert res.exit_code == 2
    assert f"error: {TRICKY}" in res.output
    # typer's own usage errors: the value is shown as given
    res = invoke("run", "--set", "[x, y][bold]")
    assert res.exit_code == 2 and "'[x, y][bold]' must look like KEY=VALUE" in flat(res.output)


def test_eval_and_train_errors_are_printed_verbatim(monkeypatch: pytest.MonkeyPatch) -> None:
    import train.eval as ev
    import train.evaluation.command as command

    def refuse(*a: Any, **kw: Any) -> Any:
        raise ev.EvalConfigError(TRICKY)

    monkeypatch.setattr(command, "plan_eval", refuse)
    res = invoke("eval", "--controllers", "idle")
    assert res.exit_code == 2 and f"error: {TRICKY}" in res.output

    import train.train as tr

    def refuse_training(*a: Any, **kw: Any) -> Any:
        raise tr.TrainConfigError(TRICKY)

    monkeypatch.setattr(tr, "train", refuse_training)
    res = invoke("train", "motivation", "--config", "x.yaml")
    assert res.exit_code == 2 and f"error: {TRICKY}" in res.output


# ---------------------------------------------------------------------------------------------
# outputs first, in every command


@pytest.fixture
def no_episodes(monkeypatch: pytest.MonkeyPatch) -> None:
    """Any episode that starts fails the test."""
    import train.run as runner

    def ran(*a: Any, **kw: Any) -> Any:
        raise AssertionError("an episode ran before the outputs were checked")

    monkeypatch.setattr(runner, "_episode", ran)


@pytest.mark.parametrize(
    ("option", "name"),
    [("--json", "m.json"), ("--video", "v.gif"), ("--trace", "trace")],
)
def test_run_checks_every_output_first(
    tmp_path: Path, no_episodes: None, option: str, name: str
) -> None:
    blocker = tmp_path / "blocker"
    blocker.write_text("keep")
    previous = tmp_path / "m.json"
    previous.write_text("previous results")
    args = ["run", "--scenario", "tiny", "--controller", "random", "--no-progress"]
    if option != "--json":  # a good --json next to the bad output: it must stay as it was
        args += ["--json", str(previous)]
    res = invoke(*args, option, str(blocker / "sub" / name))
    assert res.exit_code == 2, res.output
    assert f"error: {option} {blocker / 'sub' / name}: cannot write in" in res.output
    assert "is a file, not a folder; choose a writable path" in res.output
    assert "Traceback" not in res.output
    assert previous.read_text() == "previous results" and blocker.read_text() == "keep"
    assert listing(tmp_path) == ["blocker", "m.json"]


def test_run_json_that_is_a_folder(tmp_path: Path, no_episodes: None) -> None:
    res = invoke("run", "--scenario", "tiny", "--controller", "random", "--json", str(tmp_path))
    assert res.exit_code == 2
    assert "is a folder, not a file; give a file name, e.g." in flat(res.output)


def test_eval_and_claims_check_outputs_first(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import train.claims as claims
    import train.eval as ev
    import train.evaluation.running as running

    def ran(*a: Any, **kw: Any) -> Any:
        raise AssertionError("ran before the outputs were checked")

    monkeypatch.setattr(running, "run_controller", ran)
    monkeypatch.setattr(claims, "run_condition", ran)
    blocker = tmp_path / "f"
    blocker.write_text("keep")
    with pytest.raises(ev.EvalConfigError, match=r"^--out .*f/eval: cannot write in .*is a file"):
        ev.plan_eval("tiny", ["idle"], seeds=1, minutes=0.01, out=blocker / "eval")
    res = invoke("claims", "--scenario", "tiny", "--json", str(blocker / "c.json"))
    assert res.exit_code == 2 and "--json" in res.output and "is a file, not a folder" in res.output
    assert blocker.read_text() == "keep"


def test_train_checks_out_first(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import train.train as tr

    def built(*a: Any, **kw: Any) -> Any:
        raise AssertionError("the env was built before --out was checked")

    monkeypatch.setattr(tr, "check_config", built)
    blocker = tmp_path / "f"
    blocker.write_text("keep")
    with pytest.raises(tr.TrainConfigError, match=r"^--out .*f/runs/x: cannot write in .*file"):
        tr.train("motivation", "configs/train/tiny-motivation.yaml", out=blocker / "runs", name="x")


# ---------------------------------------------------------------------------------------------
# Ctrl-C, in process


def _interrupt_on_call(monkeypatch: pytest.MonkeyPatch, module: Any, name: str, n: int) -> None:
    """Make the ``n``-th call (0-based) of ``module.name`` raise KeyboardInterrupt."""
    original = getattr(module, name)
    calls = []

    def wrapper(*a: Any, **kw: Any) -> Any:
        calls.append(1)
        if len(calls) == n + 1:
            raise KeyboardInterrupt
        return original(*a, **kw)

    monkeypatch.setattr(module, name, wrapper)


def invoke_interrupted(
    monkeypatch: pytest.MonkeyPatch, target: tuple[Any, str, int], *args: str
) -> Any:
    """Invoke the command ``args`` with a Ctrl-C at call ``n`` of ``module.name``; it exits 130.

    ``target`` is ``(module, name, n)`` (see :func:`_interrupt_on_call`).
    """
    _interrupt_on_call(monkeypatch, *target)
    res = invoke(*args)
    assert res.exit_code == EXIT_INTERRUPTED, res.output
    return res


def test_run_ctrl_c_writes_finished_episodes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import train.run as runner

    out = tmp_path / "m.json"
    res = invoke_interrupted(
        monkeypatch, (runner, "_episode", 2), "run", "--scenario", "tiny", "--controller",
        "random", "--episodes", "5", "--max-cycles", "10", "--no-progress", "--json", str(out),
    )  # fmt: skip
    doc = json.loads(out.read_text())
    assert doc["interrupted"] is True and doc["episodes_done"] == 2
    assert [e["episode"] for e in doc["episodes"]] == [0, 1] and doc["settings"]["episodes"] == 5
    text = flat(res.output)
    assert "interrupted (Ctrl-C) after 2 of 5 episodes" in text
    assert f"metrics of the 2 finished episodes (of 5) written to {out}" in text
    # nothing finished: nothing written, an older file is kept
    out.write_text("older")
    res = invoke_interrupted(
        monkeypatch, (runner, "_episode", 0), "run", "--scenario", "tiny", "--controller",
        "random", "--json", str(out),
    )  # fmt: skip
    assert out.read_text() == "older"
    assert "no episode finished: nothing written" in flat(res.output)


def test_eval_ctrl_c_writes_finished_controllers(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import train.eval as ev
    import train.evaluation.running as running

    out = tmp_path / "eval"
    res = invoke_interrupted(
        monkeypatch, (running, "run_controller", 1), "eval", "--scenario", "tiny",
        "--controllers", "idle", "random", "--seeds", "2", "--minutes", "0.05", "--out",
        str(out), "--no-progress",
    )  # fmt: skip
    rows = ev.read_results_csv(out / "results.csv")
    assert [r["controller"] for r in rows] == ["idle", "idle"]
    report = (out / "report.md").read_text()
    assert "**Interrupted** (Ctrl-C) after 1 of 2 controllers: not evaluated: `random`" in report
    assert "interrupted (Ctrl-C) after 1 of 2 controllers" in flat(res.output)
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_claims_ctrl_c_writes_finished_conditions(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import train.claims as claims

    out = tmp_path / "c.json"
    invoke_interrupted(
        monkeypatch, (claims, "run_condition", 1), "claims", "--scenario", "tiny", "--seeds",
        "1", "--minutes", "0.02", "--conditions", "baseline", "no-fatigue", "--json", str(out),
    )  # fmt: skip
    doc = json.loads(out.read_text())
    assert doc["interrupted"] is True and [r["name"] for r in doc["results"]] == ["baseline"]


def test_evaluate_writes_what_finished_then_reraises(monkeypatch: pytest.MonkeyPatch) -> None:
    import train.eval as ev
    import train.evaluation.running as running

    written: list[Any] = []
    monkeypatch.setattr(ev, "write_outputs", lambda result, command=None: written.append(result))
    _interrupt_on_call(monkeypatch, running, "run_controller", 1)
    with pytest.raises(ev.EvalInterrupted) as info:
        ev.evaluate("tiny", ["idle", "random"], seeds=1, minutes=0.02, out="unused")
    assert isinstance(info.value, KeyboardInterrupt)
    assert info.value.result.interrupted and [r.spec.label for r in info.value.result.runs] == [
        "idle"
    ]
    assert written == [info.value.result]
    # nothing finished: nothing written
    _interrupt_on_call(monkeypatch, running, "run_controller", 0)
    with pytest.raises(ev.EvalInterrupted):
        ev.evaluate("tiny", ["idle"], seeds=1, minutes=0.02, out="unused")
    assert len(written) == 1
