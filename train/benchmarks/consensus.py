"""Consensus-based vs replicated assignment under message loss and a robot failure.

``python -m train.benchmarks.consensus`` runs the baseline controller on a scenario (default
``factory-4``) with two assignment schemes:

* ``replicated`` -- the shipped scheme: every robot runs the battery criterion on its own inbox
  and takes its own row (:class:`~hhamr_arch.coordination.coordinator.GroupCoordinator`);
* ``consensus`` -- the consensus-based auction (``assigner: consensus``,
  :mod:`hhamr_arch.coordination.consensus`): the robots exchange claim tables over the same
  channel and agree on the winners;

each under 0 %, 10 %, 30 % and 50 % message loss (the channel's ``loss_probability``; range and
latency as configured), and in every condition robot 0 fails (stops, falls silent) at the first
step after half time at which it drives between sites, as in ``hhamr claims``. ``--episodes``
episodes of ``--minutes`` simulated minutes run side by side on the batched core (env seeds from
one batch generator seeded with ``--seed``: the same episodes in every row).

Per episode it measures:

* ``conflict_fraction`` -- the fraction of ticks at which two or more working robots execute
  one *single-slot* mission (a mission with one slot in the active tactic that is not its
  default: battery charging, and reception under merchandise dispatch);
* ``disagreement_fraction`` and ``agreement_spell_s`` -- the fraction of ticks at which the
  working robots' views of the assignment differ (replicated: the rows each robot computed on its
  inbox; consensus: each robot's table of slot winners), and the mean length (s) of a spell of
  disagreement: the time to agreement after whatever caused it;
* ``failure_agreement_s`` -- from the failure until every survivor's view agrees and leaves the
  failed robot out (its slot reassigned);
* ``messages_per_robot_s`` -- broadcasts per working robot and second (both schemes broadcast
  once per tick; the consensus message carries ``4 R`` more floats, ``payload_floats``), and
  ``claim_changes_per_robot_h`` -- claims made or given up per robot and hour (consensus: what an
  event-driven implementation would have to send beyond a heartbeat);
* ``deliveries_per_hour``.

It writes ``consensus.json`` (every value, per episode, with the command and commit) and
``consensus.md`` (the table: mean and 95 % bootstrap CI over the episodes) into ``--out``
(default ``docs/results/consensus``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from contextlib import nullcontext
from dataclasses import asdict, dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from hhamr_arch.util.files import git_commit
from train.outputs import write_text_atomic
from train.rollout import RolloutHook, rollout_steps, run_to_end

__all__ = ["LOSSES", "SCHEMES", "ConsensusResult", "Episodes", "main", "run_condition"]

#: Scheme name -> the assigner of the coordination YAML it runs.
SCHEMES: dict[str, str] = {"replicated": "battery_criterion", "consensus": "consensus"}
#: Message-loss probabilities measured.
LOSSES: tuple[float, ...] = (0.0, 0.1, 0.3, 0.5)


@dataclass
class ConsensusResult:
    """What one scheme measured at one loss level, one list entry per episode (env)."""

    scheme: str
    loss: float
    minutes: float
    deliveries_per_hour: list[float]
    conflict_fraction: list[float]
    disagreement_fraction: list[float]
    agreement_spell_s: list[float]
    failure_agreement_s: list[float]
    messages_per_robot_s: list[float]
    claim_changes_per_robot_h: list[float]
    payload_floats: int = 0
    killed_at_s: list[float] = field(default_factory=list)
    wall_s: float = 0.0


def _controller_kwargs(assigner: str, tmp: Path, config: str | None = None) -> dict[str, Any]:
    """Return controller keyword arguments that swap the coordination file's assigner."""
    from hhamr_arch.yamlio import load_yaml
    from policies.baseline.controller import load_baseline_config

    base: dict[str, Any] = {} if config is None else {"config": config}
    if assigner == "battery_criterion":
        return base
    cfg, folder = load_baseline_config(config)
    doc = load_yaml(folder / cfg.coordination, what="coordination config", mapping=True)
    doc["assignment"]["assigner"] = assigner
    path = tmp / f"coordination-{assigner}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return {**base, "coordination": str(path.resolve())}


class _Watch(RolloutHook):
    """Fails robot ``kill`` after half time while it drives; measures agreement and conflicts."""

    def __init__(self, core: Any, ctl: Any, steps: int, kill: int) -> None:
        from hhamr_arch.coordination.tactics import NO_MISSION

        self.core, self.ctl, self.steps, self.kill = core, ctl, steps, kill
        e = core.n_envs
        ts = ctl.coordinator.tactics
        m = ts.n_missions
        counts = (ts.slot_mission[:, :, None] == np.arange(m)).sum(axis=1)  # (T, M)
        self.single = (counts == 1) & (ts.default_mission[:, None] != np.arange(m))
        self.no_mission = NO_MISSION
        self.failed = np.zeros(e, dtype=bool)
        self.fail_at = np.full(e, -1, dtype=np.int64)
        self.recovered_at = np.full(e, -1, dtype=np.int64)
        self.conflict = np.zeros(e)
        self.disagree = np.zeros(e)
        self.spell_start = np.full(e, -1, dtype=np.int64)
        self.spells: list[list[int]] = [[] for _ in range(e)]
        self.sent = np.zeros(e)

    def before_act(self, t: int) -> None:
        """Fail the robot where it is due (see the module docstring)."""
        if t < self.steps // 2:
            return
        core, ctl, k = self.core, self.ctl, self.kill
        now = ~self.failed & ctl.navigating_submissions[ctl.system.sub[:, k]] & core.alive[:, k]
        if now.any():
            mask = np.zeros((core.n_envs, core.n_robots), dtype=bool)
            mask[now, k] = True
            core.disable_robots(mask)
            ctl.disable_robots(mask)
            self.failed |= now
            self.fail_at[now] = t

    def _views(self) -> tuple[Any, bool]:
        """Every robot's view of the assignment and whether it is a slot-winner table."""
        coord = self.ctl.coordinator
        if coord.exchange is not None:
            return coord.exchange.winner, True
        return coord._view_assign, False  # the row every robot computed on its inbox

    def after_step(self, t: int, res: Any) -> None:
        """Count conflicts, disagreement spells, broadcasts and the recovery after the failure."""
        coord = self.ctl.last_coordination
        live = self.core.alive.copy()
        live[self.failed, self.kill] = False
        e = np.arange(self.core.n_envs)
        mission = np.where(live, coord.mission, self.no_mission)
        on = (mission[:, :, None] == np.arange(self.single.shape[1])) & live[:, :, None]
        crowded = (on.sum(axis=1) >= 2) & self.single[coord.tactic]
        self.conflict += crowded.any(axis=1)
        views, winners = self._views()
        first = np.argmax(live, axis=1)
        ref = views[e, first]
        cols = np.ones(views.shape[2], dtype=bool)[None] if winners else live
        same = ((views == ref[:, None, :]) | ~cols[:, None, :]).all(axis=2) | ~live
        agree = same.all(axis=1)
        self.disagree += ~agree
        begins = ~agree & (self.spell_start < 0)
        self.spell_start[begins] = t
        ends = agree & (self.spell_start >= 0)
        for i in np.flatnonzero(ends):
            self.spells[i].append(int(t - self.spell_start[i]))
        self.spell_start[ends] = -1
        self.sent += live.sum(axis=1)
        if winners:
            gone = ~(views == self.kill).any(axis=2)
        else:
            gone = views[:, :, self.kill] == self.no_mission
        out = (gone | ~live).all(axis=1)
        done = self.failed & (self.recovered_at < 0) & agree & out & (t > self.fail_at)
        self.recovered_at[done] = t


@dataclass(frozen=True)
class Episodes:
    """The episodes every condition runs: scenario, batch size, length, seed, failing robot."""

    scenario: str = "factory-4"
    episodes: int = 8
    minutes: float = 20.0
    seed: int = 0
    kill_robot: int = 0
    #: The baseline controller file every condition starts from (None: the shipped one).
    config: str | None = None


def run_condition(scheme: str, loss: float, runs: Episodes = Episodes()) -> ConsensusResult:
    """Run one scheme at one loss level on ``runs.episodes`` batched envs (module docstring).

    Raises:
        ValueError: For an unknown scheme, a loss outside [0, 1] or a robot out of range.

    """
    scenario, episodes, minutes = runs.scenario, runs.episodes, runs.minutes
    seed, kill_robot = runs.seed, runs.kill_robot
    import hhamr_env
    from hhamr_arch.coordination.consensus import ConsensusExchange
    from policies.baseline import BaselineController

    if scheme not in SCHEMES:
        raise ValueError(f"unknown scheme {scheme!r}; known: {list(SCHEMES)}")
    if not 0.0 <= loss <= 1.0:
        raise ValueError(f"loss must lie in [0, 1], got {loss}")
    probe = hhamr_env.load_scenario(scenario)
    steps = round(minutes * 60.0 / probe.control.dt)
    core = hhamr_env.WarehouseCore(
        probe, n_envs=episodes, seed=seed, auto_reset=False, max_cycles=steps
    )
    if not 0 <= kill_robot < core.n_robots:
        raise ValueError(f"kill_robot {kill_robot} out of range: {core.n_robots} robots")
    with tempfile.TemporaryDirectory() as tmp:
        ctl = BaselineController(
            core.scenario, episodes, **_controller_kwargs(SCHEMES[scheme], Path(tmp), runs.config)
        )
    ctl.channel.loss_probability = float(loss)
    obs = core.reset(seed=seed)
    ctl.reset(obs, seed=seed, start_pose=core.start_pose_estimate.copy())
    hook = _Watch(core, ctl, steps, kill_robot)
    wall = run_to_end(rollout_steps(core, ctl, obs, steps, None, [hook])).wall_seconds
    m = core.episode_metrics()
    dt, hours = core.dt, steps * core.dt / 3600.0
    exchange = ctl.coordinator.exchange
    if not isinstance(exchange, ConsensusExchange):
        exchange = None
    changes = np.zeros(episodes) if exchange is None else exchange.changes.astype(float)
    robot_s = np.maximum(hook.sent, 1.0) * dt
    rec = np.where(hook.recovered_at >= 0, (hook.recovered_at - hook.fail_at) * dt, math.nan)
    return ConsensusResult(
        scheme=scheme,
        loss=float(loss),
        minutes=minutes,
        deliveries_per_hour=(np.asarray(m["deliveries"]) / hours).tolist(),
        conflict_fraction=(hook.conflict / steps).tolist(),
        disagreement_fraction=(hook.disagree / steps).tolist(),
        agreement_spell_s=[float(np.mean(s)) * dt if s else 0.0 for s in hook.spells],
        failure_agreement_s=np.where(hook.failed, rec, math.nan).tolist(),
        messages_per_robot_s=(hook.sent / robot_s).tolist(),
        claim_changes_per_robot_h=(changes / (robot_s / 3600.0)).tolist(),
        payload_floats=0 if exchange is None else int(exchange.payload_width),
        killed_at_s=np.where(hook.failed, hook.fail_at * dt, math.nan).tolist(),
        wall_s=wall,
    )


#: Columns of the markdown table: result field -> heading (mean and 95 % CI over episodes).
COLUMNS: dict[str, str] = {
    "conflict_fraction": "conflict ticks (fraction)",
    "disagreement_fraction": "views disagree (fraction)",
    "agreement_spell_s": "time to agreement s",
    "failure_agreement_s": "failure to agreement s",
    "claim_changes_per_robot_h": "claim changes / robot / h",
    "deliveries_per_hour": "deliveries / h",
}


def _mean_ci(values: list[float], scale: float = 1.0) -> tuple[float, float, float]:
    from train.report import bootstrap_ci

    a = np.asarray(values, dtype=float)
    a = a[np.isfinite(a)] * scale
    if a.size == 0:
        return math.nan, math.nan, math.nan
    lo, hi = bootstrap_ci(a)
    return float(a.mean()), float(lo), float(hi)


def summary(r: ConsensusResult) -> dict[str, Any]:
    """Mean and 95 % bootstrap CI of every measured field of one condition."""
    out: dict[str, Any] = {"scheme": r.scheme, "loss": r.loss, "episodes": len(r.conflict_fraction)}
    for key in (*COLUMNS, "messages_per_robot_s"):
        mean, lo, hi = _mean_ci(getattr(r, key))
        out[key] = {"mean": mean, "ci_low": lo, "ci_high": hi}
    out["payload_floats"] = r.payload_floats
    out["failures_recovered"] = int(np.isfinite(r.failure_agreement_s).sum())
    out["failures"] = int(np.isfinite(r.killed_at_s).sum())
    return out


def _fmt(s: dict[str, float]) -> str:
    if not math.isfinite(s["mean"]):
        return "-"
    d = 3 if abs(s["mean"]) < 1 else 1
    return f"{s['mean']:.{d}f} ({s['ci_low']:.{d}f} to {s['ci_high']:.{d}f})"


def markdown_table(results: list[ConsensusResult], command: str) -> str:
    """Render the comparison table in markdown."""
    rows = [summary(r) for r in results]
    n = rows[0]["episodes"] if rows else 0
    minutes = results[0].minutes if results else 0
    lines = [
        f"# Consensus-based vs replicated assignment: {n} episodes x {minutes:g} simulated "
        "minutes, robot 0 fails after half time",
        "",
        f"Regenerate with `{command}`. Mean (95 % bootstrap CI) over the episodes.",
        "",
        "| scheme | loss | " + " | ".join(COLUMNS.values()) + " | broadcasts / robot / s "
        "| floats per message |",
        "|---|---|" + "---|" * (len(COLUMNS) + 2),
    ]
    body = [
        f"| {s['scheme']} | {100 * s['loss']:.0f} % | "
        + " | ".join(_fmt(s[k]) for k in COLUMNS)
        + f" | {s['messages_per_robot_s']['mean']:.1f} | {11 + s['payload_floats']} |"
        for s in rows
    ]
    return "\n".join([*lines, *body, ""])


def write_outputs(out: Path, results: list[ConsensusResult], meta: dict[str, Any]) -> None:
    """Write ``consensus.md`` and ``consensus.json`` into ``out`` (``meta["command"]`` runs it)."""
    command = meta["command"]
    partial_note = "" if meta.get("complete", True) else "\n(partial: still running or stopped)\n"
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "consensus.md", markdown_table(results, command) + partial_note)
    record = {
        "command": command,
        "commit": git_commit()[0],
        "args": meta,
        "summary": [summary(r) for r in results],
        "results": [asdict(r) for r in results],
    }
    write_text_atomic(out / "consensus.json", json.dumps(record, indent=2) + "\n")


#: The command's options (``argparse`` keywords by flag).
OPTIONS: dict[str, dict[str, Any]] = {
    "--scenario": {"default": "factory-4", "help": "scenario preset or YAML path"},
    "--episodes": {"type": int, "default": 8, "help": "episodes per condition (>= 2)"},
    "--minutes": {"type": float, "default": 20.0, "help": "simulated minutes per episode"},
    "--seed": {"type": int, "default": 0, "help": "seed of the batch and the controller"},
    "--schemes": {"nargs": "*", "default": list(SCHEMES), "choices": list(SCHEMES)},
    "--losses": {"nargs": "*", "type": float, "default": list(LOSSES), "help": "in [0, 1]"},
    "--out": {"type": Path, "default": Path("docs/results/consensus")},
    "--jobs": {"type": int, "default": 1, "help": "conditions run in parallel (>= 1)"},
    "--config": {
        "default": None,
        "help": "baseline controller file (default: the shipped configs/controllers/baseline.yaml)",
    },
}


def _run_job(runs: Episodes, job: tuple[str, float]) -> ConsensusResult:
    """Run one (scheme, loss) job (a top-level function: it runs in worker processes)."""
    return run_condition(job[0], job[1], runs)


def main(argv: list[str] | None = None) -> None:
    """Parse arguments, run every scheme and loss level, write the table and the JSON."""
    argv = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(
        prog="python -m train.benchmarks.consensus", description=__doc__.split("\n\n")[0]
    )
    for flag, options in OPTIONS.items():
        p.add_argument(flag, **options)
    args = p.parse_args(argv)
    refusals = [
        (args.episodes < 2, f"--episodes must be >= 2 (confidence intervals), got {args.episodes}"),
        (args.jobs < 1, f"--jobs must be >= 1, got {args.jobs}"),
        (
            not (math.isfinite(args.minutes) and args.minutes > 0),
            f"--minutes must be a positive number, got {args.minutes}",
        ),
        (
            any(not 0.0 <= x <= 1.0 for x in args.losses),
            f"--losses must lie in [0, 1], got {args.losses}",
        ),
    ]
    for refused, message in refusals:
        if refused:
            p.error(message)
    if args.config is not None:
        from hhamr_arch.errors import SpecError
        from policies.baseline.controller import load_baseline_config

        try:
            load_baseline_config(args.config)
        except SpecError as exc:
            p.error(f"--config: {exc}")
    try:  # fail before the runs, not after them (and leave earlier results alone)
        args.out.mkdir(parents=True, exist_ok=True)
        tempfile.NamedTemporaryFile(dir=args.out).close()
    except OSError as exc:
        p.error(f"cannot write into --out {str(args.out)!r}: {exc}")
    jobs = [(s, x) for x in args.losses for s in args.schemes]
    command = " ".join(["python -m train.benchmarks.consensus", *argv])
    runs = Episodes(args.scenario, args.episodes, args.minutes, args.seed, config=args.config)
    t0 = time.perf_counter()
    results: list[ConsensusResult] = []
    with ProcessPoolExecutor(max_workers=args.jobs) if args.jobs > 1 else nullcontext() as pool:
        run = partial(_run_job, runs)
        for r in (pool.map if pool is not None else map)(run, jobs):
            results.append(r)
            s = summary(r)
            print(
                f"{r.scheme:>10} loss {r.loss:.2f}: conflicts {_fmt(s['conflict_fraction'])}, "
                f"agreement {_fmt(s['agreement_spell_s'])} s, {_fmt(s['deliveries_per_hour'])} "
                f"deliveries/h, {r.wall_s:.0f} s",
                flush=True,
            )
            meta = {**vars(args), "out": str(args.out), "command": command}
            meta["wall_s"] = round(time.perf_counter() - t0, 1)
            meta["complete"] = len(results) == len(jobs)
            write_outputs(args.out, results, meta)
    print(f"written to {args.out}/consensus.md and consensus.json")


if __name__ == "__main__":
    main()
