"""Sim-to-sim summary: one table of 2D against MuJoCo from ``hhamr eval`` reports.

Each sub-folder of ``FOLDER`` is an ``hhamr eval`` output (``results.csv`` and ``report.md``)
of two controllers: one controller on the 2D core first (the reference), the same controller
on the MuJoCo core second (``NAME@2d`` and ``NAME@mujoco``, or two labels of a preset), on the
same seeds. The summary gives, per report and metric, both means with their 95 % bootstrap
CIs and the paired difference MuJoCo - 2D with its CI (:mod:`train.reporting.stats`, the
statistics of the reports themselves), and writes ``FOLDER/README.md``::

    python -m train.benchmarks.sim_to_sim docs/results/sim-to-sim-baseline

``--check-sensors SCENARIO`` checks that the MuJoCo core's rangefinders and landmark
detections read what the 2D core's do at the same poses while the baseline drives
(:func:`sensor_check`)::

    python -m train.benchmarks.sim_to_sim --check-sensors factory-4 --minutes 2 \
        --json docs/results/sim-to-sim-baseline/sensor-check-factory-4.json

``--diagnose SCENARIO`` looks at why a controller does worse in MuJoCo: it runs the baseline
on one seed on both cores and writes, per robot, what dead reckoning and contacts did
(:func:`diagnose`)::

    python -m train.benchmarks.sim_to_sim --diagnose factory-4 --minutes 2 \
        --json docs/results/sim-to-sim-baseline/diagnosis-factory-4.json
"""

from __future__ import annotations

import argparse
import collections
import csv
import json
import math
import sys
from pathlib import Path
from typing import Any, cast

import numpy as np

from train.reporting.stats import bootstrap_ci, paired_difference

#: The metrics of the sim-to-sim tables (CSV column, heading).
METRICS = (
    ("deliveries_per_hour", "deliveries / h"),
    ("collisions", "collisions"),
    ("pose_rmse_m", "pose RMSE (m)"),
    ("stuck_fraction", "stuck fraction"),
)


def _fmt(v: float) -> str:
    return "–" if not math.isfinite(v) else f"{v:.3f}" if abs(v) < 1 else f"{v:.1f}"


def _mean_ci(x: np.ndarray) -> str:
    lo, hi = bootstrap_ci(x)
    return f"{_fmt(float(np.nanmean(x)))} [{_fmt(lo)}, {_fmt(hi)}]"


def summarise(folder: Path) -> list[str]:
    """Return the markdown rows of one eval report folder (two controllers, paired seeds)."""
    with (folder / "results.csv").open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    labels = list(dict.fromkeys(r["controller"] for r in rows))
    if len(labels) != 2:
        raise ValueError(f"{folder}: expected two controllers (2D, MuJoCo), found {labels}")
    by = {c: [r for r in rows if r["controller"] == c] for c in labels}
    n = len(by[labels[0]])
    minutes = float(by[labels[0]][0]["sim_seconds"]) / 60.0
    out = []
    for col, head in METRICS:
        a, b = (np.array([float(r[col]) for r in by[c]]) for c in labels)
        d = paired_difference(b, a)
        diff = f"{_fmt(d.mean)} [{_fmt(d.ci_low)}, {_fmt(d.ci_high)}]"
        out.append(
            f"| [{folder.name}]({folder.name}/report.md) | {n} x {minutes:g} min | {head} | "
            f"{_mean_ci(a)} | {_mean_ci(b)} | {'**' + diff + '**' if d.excludes_zero else diff} |"
        )
    return out


def _by_controller(folder: Path) -> tuple[list[str], dict[str, list[dict[str, str]]]]:
    with (folder / "results.csv").open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    labels = list(dict.fromkeys(r["controller"] for r in rows))
    if len(labels) != 2:
        raise ValueError(f"{folder}: expected two controllers (2D, MuJoCo), found {labels}")
    by = {c: sorted((r for r in rows if r["controller"] == c), key=lambda r: int(r["episode"]))
          for c in labels}  # fmt: skip
    return labels, by


def contact_rows(default: Path, contact: Path) -> list[str]:
    """Markdown rows: ``contact`` (``NAME-contact``) against ``default`` (``NAME``), per core.

    Both folders hold the same scenario, seeds and length (one seed, one world on either
    run), so the difference contact - default is paired by episode.
    """
    la, da = _by_controller(default)
    lb, db = _by_controller(contact)
    out = []
    for core, ka, kb in (("2D", la[0], lb[0]), ("MuJoCo", la[1], lb[1])):
        a_rows, b_rows = da[ka], db[kb]
        if [r["episode"] for r in a_rows] != [r["episode"] for r in b_rows]:
            raise ValueError(f"{default} and {contact}: the episodes differ")
        minutes = float(a_rows[0]["sim_seconds"]) / 60.0
        for col, head in METRICS:
            a, b = (np.array([float(r[col]) for r in rs]) for rs in (a_rows, b_rows))
            d = paired_difference(b, a)
            diff = f"{_fmt(d.mean)} [{_fmt(d.ci_low)}, {_fmt(d.ci_high)}]"
            diff = f"**{diff}**" if d.excludes_zero else diff
            out.append(
                f"| {default.name} | {core} | {len(a)} x {minutes:g} min | {head} | "
                f"{_mean_ci(a)} | {_mean_ci(b)} | {diff} |"
            )
    return out


#: Sibling reports ``NAME-SUFFIX`` that :func:`table` compares with ``NAME`` (the same scenario,
#: seeds and length with another controller configuration): suffix -> what the run changes.
VARIANTS = {
    "contact": (
        "the contact preset (`configs/controllers/baseline-contact.yaml`: the bumper back-off "
        "and `contact_inflation`)"
    ),
    "inflation": "`contact_inflation` alone (no bumper back-off)",
}


def table(folder: Path) -> str:
    """Return the summary table of every report under ``folder``.

    Where a report ``NAME`` has a sibling ``NAME-SUFFIX`` for a suffix of :data:`VARIANTS`
    (e.g. ``NAME-contact``, the same run with ``configs/eval/sim-to-sim-contact.yaml``), a
    further table per suffix gives that run against ``NAME`` on each core
    (:func:`contact_rows`).
    """
    lines = [
        "| report | seeds x length | metric | 2D [95 % CI] | MuJoCo [95 % CI] "
        "| MuJoCo - 2D, paired [95 % CI] |",
        "|---|---|---|---:|---:|---:|",
    ]
    subs = sorted(p for p in folder.iterdir() if (p / "results.csv").is_file())
    for sub in subs:
        lines += summarise(sub)
    for suffix, what in VARIANTS.items():
        pairs = [
            (p, folder / f"{p.name}-{suffix}")
            for p in subs
            if folder / f"{p.name}-{suffix}" in subs
        ]
        if not pairs:
            continue
        lines += [
            "",
            f"`NAME-{suffix}`, {what}, against the default `NAME`, each core on the same seeds:",
            "",
            f"| report | core | seeds x length | metric | default [95 % CI] | {suffix} "
            f"[95 % CI] | {suffix} - default, paired [95 % CI] |",
            "|---|---|---|---|---:|---:|---:|",
        ]
        for a, b in pairs:
            lines += contact_rows(a, b)
    # both variants of one report: what the bumper back-off adds to contact_inflation alone
    both = [
        (folder / f"{p.name}-inflation", folder / f"{p.name}-contact")
        for p in subs
        if {folder / f"{p.name}-inflation", folder / f"{p.name}-contact"} <= set(subs)
    ]
    if both:
        lines += [
            "",
            "`NAME-contact` against `NAME-inflation` (what the bumper back-off adds to "
            "`contact_inflation`), each core on the same seeds:",
            "",
            "| report | core | seeds x length | metric | inflation [95 % CI] | contact [95 % CI] "
            "| contact - inflation, paired [95 % CI] |",
            "|---|---|---|---|---:|---:|---:|",
        ]
        for a, b in both:
            lines += contact_rows(a, b)
    return "\n".join(lines)


#: The contact inflation of ``configs/controllers/baseline-contact.yaml`` (a test checks
#: that they agree).
CONTACT_INFLATION = {"position_rate": 0.4, "heading_rate": 0.5}

#: A robot whose action asks for less than this fraction of its top speed and turn rate is
#: standing (so that what it moves then, it was pushed).
STANDING = 0.05


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.remainder(a + math.pi, 2 * math.pi) - math.pi


def diagnose(
    scenario: str,
    minutes: float = 2.0,
    seed: int = 0,
    contact_inflation: bool = False,
    coordination: str | None = None,
) -> dict[str, Any]:
    """Run the baseline on one seed on both cores; return per-robot dead-reckoning and contacts.

    Per core and robot: the mean and final position error of the controller's pose estimate,
    the heading the odometry (as observed, noise included) reported against the true heading
    change summed over the steps (``odometry_heading_error_rad`` against ``true_turn_rad``)
    and the same for the translation, the fraction of steps in contact, the collisions, and
    how far the robot moved while it stood (``pushed_m``: actions below :data:`STANDING`).
    On the 2D core a push-out is motion the odometry reads; on the MuJoCo core a pushed
    robot's wheels skid and its encoders do not see it. ``gate_rejected_fraction``: the
    fraction of the robot's landmark detections that the EKF's innovation gate rejected (a
    filter whose pose error has outgrown its covariance rejects true detections and cannot
    recover). ``contact_inflation`` runs the baseline with the preset
    ``baseline-contact.yaml``'s :class:`~policies.baseline.controller.ContactInflationConfig`.
    ``coordination`` names the coordination file; None runs the default controller's
    (``configs/controllers/baseline.yaml``: the paper's coordination), and the JSON records
    which one ran.
    """
    from hhamr_env.mujoco_core import MujocoCore
    from hhamr_env.warehouse.core import WarehouseCore
    from hhamr_env.warehouse.scenario import load_scenario
    from policies.registry import make_controller

    out: dict[str, Any] = {"scenario": scenario, "minutes": minutes, "seed": seed}
    extra: dict[str, Any] = {} if coordination is None else {"coordination": coordination}
    if contact_inflation:
        extra["contact_inflation"] = dict(CONTACT_INFLATION)
    out["controller_args"] = extra
    out["coordination"] = coordination or "default (configs/controllers/baseline.yaml)"
    cores: dict[str, Any] = {"2d": WarehouseCore, "mujoco": MujocoCore}
    for physics, cls in cores.items():
        steps = max(1, round(minutes * 60 / load_scenario(scenario).control.dt))
        core = cls(scenario, 1, seed=seed, auto_reset=False, max_cycles=steps)
        ctrl = make_controller("baseline", core.scenario, 1, **extra)
        obs = core.reset(seed=seed)
        ctrl.reset(obs, seed=seed, start_pose=core.start_pose_estimate.copy())
        odo = core.layout["odometry"].slice
        n = core.n_robots
        err = np.zeros((steps, n))
        dth_err, turn, dxy_err, contact, pushed = (np.zeros(n) for _ in range(5))
        collisions = np.zeros(n, dtype=np.int64)
        accepted, rejected = np.zeros(n), np.zeros(n)
        partners: list[collections.Counter[str]] = [collections.Counter() for _ in range(n)]
        in_sub: list[collections.Counter[str]] = [collections.Counter() for _ in range(n)]
        sub_names = cast(Any, ctrl).system.submission_names
        prev = core.true_pose[0].copy()
        for k in range(steps):
            act = ctrl.act(obs)
            diag = ctrl.diagnostics()
            est, sub = diag["pose_estimate"][0], diag["submission"][0]
            err[k] = np.hypot(*(est[:, :2] - core.true_pose[0, :, :2]).T)
            loc = getattr(ctrl, "localiser", None)  # the EKF's gate masks of this tick
            acc, rej = getattr(loc, "last_accepted", None), getattr(loc, "last_rejected", None)
            if acc is not None and rej is not None:
                accepted += acc[0].sum(axis=-1)
                rejected += rej[0].sum(axis=-1)
            res = core.step(act)
            obs = res.obs
            pose = core.true_pose[0].copy()
            o = res.obs[0, :, odo].astype(np.float64)
            dth = _wrap(pose[:, 2] - prev[:, 2])
            c, s_ = np.cos(prev[:, 2]), np.sin(prev[:, 2])
            d = pose[:, :2] - prev[:, :2]
            fx, fy = c * d[:, 0] + s_ * d[:, 1], -s_ * d[:, 0] + c * d[:, 1]
            dth_err += np.abs(o[:, 2] - dth)
            turn += np.abs(dth)
            dxy_err += np.hypot(o[:, 0] - fx, o[:, 1] - fy)
            contact += res.events.in_contact[0]
            for i in np.flatnonzero(res.events.in_contact[0]).tolist():
                in_sub[i][sub_names[int(sub[i])]] += 1
            if physics == "mujoco":
                for i, what in _contact_partners(core):
                    partners[i][what] += 1
            collisions += res.events.collisions[0]
            standing = np.abs(act[0, :, :2]).max(axis=1) < STANDING
            pushed += np.where(standing, np.hypot(d[:, 0], d[:, 1]), 0.0)
            prev = pose
        out[physics] = {
            "deliveries": int(core.episode_metrics()["deliveries"][0]),
            "robots": [
                {
                    "robot": i,
                    "pose_error_mean_m": float(err[:, i].mean()),
                    "pose_error_final_m": float(err[-1, i]),
                    "odometry_heading_error_rad": float(dth_err[i]),
                    "true_turn_rad": float(turn[i]),
                    "odometry_translation_error_m": float(dxy_err[i]),
                    "contact_fraction": float(contact[i] / steps),
                    "collisions": int(collisions[i]),
                    "pushed_m": float(pushed[i]),
                    "gate_rejected_fraction": float(
                        rejected[i] / max(accepted[i] + rejected[i], 1.0)
                    ),
                    "contact_submissions": _fractions(in_sub[i], steps),
                    **(
                        {"contact_partners": _fractions(partners[i], steps)}
                        if physics == "mujoco"
                        else {}
                    ),
                }
                for i in range(n)
            ],
        }
    return out


def _fractions(counts: collections.Counter[str], steps: int) -> dict[str, float]:
    """Return ``counts`` as fractions of ``steps``, largest first."""
    return {k: round(v / steps, 4) for k, v in counts.most_common()}


def _contact_partners(core: Any) -> list[tuple[int, str]]:
    """Return the (robot, what it touches) pairs of env 0's MuJoCo contacts this step, once each.

    ``what`` is ``robot`` for a teammate's chassis; for the static geometry the map's name
    (``core.map``: interior walls ``wall_K``, the scenario's obstacle names, dock, box and
    dispatch names; ``hall_wall_K`` the hall's boundary); else the touched geom's or its body's
    name (e.g. ``freight_K``). Only chassis contacts count (wheels and casters on the floor are
    not bumper contacts, as in the core).
    """
    import mujoco

    m, dat, geom_robot = core.model, core.datas[0], core.wm.geom_robot
    static = {f"rect_{k}": r.name for k, r in enumerate(core.map.rects)}
    static.update({f"circle_{k}": c.name for k, c in enumerate(core.map.circles)})
    seen: set[tuple[int, str]] = set()
    for g1, g2 in dat.contact.geom[: dat.ncon].tolist():
        for a, b in ((g1, g2), (g2, g1)):
            robot = int(geom_robot[a])
            if robot < 0:
                continue
            if geom_robot[b] >= 0:
                what = "robot"
            else:
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, b) or str(
                    mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[b]))
                )
                what = static.get(name, name)
            seen.add((robot, what))
    return sorted(seen)


class _PosesWorld:
    """A world generator that starts every env from given poses (queues and boxes empty)."""

    def __init__(self, pose: np.ndarray, n_docks: int, max_queue: int) -> None:
        self.pose, self.n_docks, self.max_queue = pose, n_docks, max_queue

    def __call__(self, rng: np.random.Generator, n_envs: int) -> Any:
        from hhamr_env.warehouse.generator import InitialWorld

        n = self.pose.shape[0]
        return InitialWorld(
            pose=np.repeat(self.pose[None], n_envs, axis=0),
            battery=np.full((n_envs, n), 100.0),
            phase=np.ones(n_envs, dtype=np.int64),
            queue=np.full((n_envs, self.n_docks, self.max_queue), -1, dtype=np.int64),
            queue_len=np.zeros((n_envs, self.n_docks), dtype=np.int64),
        )


def sensor_check(
    scenario: str, minutes: float = 2.0, seed: int = 0, every: int = 5
) -> dict[str, Any]:
    """Compare the MuJoCo core's range sensors and landmark detections with the 2D core's.

    The baseline drives the MuJoCo core (sensor noise off) for ``minutes``; every ``every``
    steps a 2D core is started at the MuJoCo robots' true poses and its first observation is
    compared with the MuJoCo observation of that step, ray by ray (IR ring and laser) and
    slot by slot (landmark detections): the same geometry must give the same readings whatever
    the robots are doing (pressed together, against walls, carrying freight). Also the largest
    chassis tilt (a tilted ray plane could pass over a robot's chassis). Noise is off on both
    cores so that a difference is geometry, not noise.
    """
    from hhamr_env.mujoco_core import MujocoCore
    from hhamr_env.warehouse.core import WarehouseCore
    from hhamr_env.warehouse.scenario import load_scenario
    from policies.registry import make_controller

    sc = load_scenario(scenario)
    quiet: dict[str, Any] = {
        f"sensors.landmarks.{k}": 0.0
        for k in ("range_noise_std", "range_noise_per_metre", "bearing_noise_std_deg")
    }
    for name, rt in sc.robot_types.items():
        for sensor in ("ir_ring", "laser"):
            if getattr(rt, sensor) is not None:
                quiet[f"robot_types.{name}.{sensor}.noise_std"] = 0.0
    steps = max(1, round(minutes * 60 / sc.control.dt))
    core = MujocoCore(scenario, 1, seed=seed, auto_reset=False, max_cycles=steps, **quiet)
    ctrl = make_controller("baseline", core.scenario, 1, coordination="baseline/coordination.yaml")
    obs = core.reset(seed=seed)
    ctrl.reset(obs, seed=seed, start_pose=core.start_pose_estimate.copy())
    lay = core.layout
    parts = {
        "ir": (lay["ir_valid"].slice, lay["ir_ranges"].slice),
        "laser": (lay["laser_valid"].slice, lay["laser_ranges"].slice),
    }
    lm = lay["landmarks"].slice
    n_docks, max_queue = core.params.statics.dock_pick.shape[0], int(core.params.max_queue)
    worst = {"ir": 0.0, "laser": 0.0, "landmarks": 0.0}
    count = {"ir": 0, "laser": 0, "landmarks": 0}
    over = {"ir": 0, "laser": 0, "landmarks": 0}
    tilt, checks, in_contact = 0.0, 0, 0
    qadr = core.wm.robot_qpos
    for k in range(steps):
        res = core.step(ctrl.act(obs))
        obs = res.obs
        for a in qadr.tolist():  # the chassis z axis against the vertical
            qx, qy = core.datas[0].qpos[a + 4 : a + 6]
            tilt = max(tilt, math.degrees(math.acos(min(1.0, 1.0 - 2.0 * (qx * qx + qy * qy)))))
        if k % every:
            continue
        checks += 1
        in_contact += int(res.events.in_contact[0].sum())
        world = _PosesWorld(np.array(core.true_pose[0]), n_docks, max_queue)
        ref = WarehouseCore(scenario, 1, generator=world, max_cycles=2, **quiet).reset(seed=seed)
        for name, (valid, rays) in parts.items():
            has = ref[0, :, valid][:, 0] > 0
            d = np.abs(ref[0, has, rays] - obs[0, has, rays])
            count[name] += d.size
            over[name] += int((d > 0.01).sum())
            worst[name] = max(worst[name], float(d.max(initial=0.0)))
        d = np.abs(ref[0, :, lm] - obs[0, :, lm])
        count["landmarks"] += d.size
        over["landmarks"] += int((d > 1e-4).sum())
        worst["landmarks"] = max(worst["landmarks"], float(d.max(initial=0.0)))
    return {
        "scenario": scenario,
        "minutes": minutes,
        "seed": seed,
        "checked_steps": checks,
        "robot_steps_in_contact_at_the_checks": in_contact,
        "readings": count,
        "readings_off_by_more_than_1cm": {k: over[k] for k in ("ir", "laser")},
        "landmark_entries_off_by_more_than_1e-4": over["landmarks"],
        "worst_difference": worst,
        "max_chassis_tilt_deg": tilt,
    }


def diagnosis_markdown(d: dict[str, Any]) -> str:
    """Return the per-robot table of :func:`diagnose`'s result (markdown)."""
    lines = [
        "| core | robot | pose error mean / final (m) | odometry heading error / true turn "
        "(rad) | odometry translation error (m) | in contact | collisions | pushed (m) "
        "| landmarks gated out |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for physics in ("2d", "mujoco"):
        for r in d[physics]["robots"]:
            lines.append(
                f"| {physics} | {r['robot']} | {r['pose_error_mean_m']:.3f} / "
                f"{r['pose_error_final_m']:.3f} | {r['odometry_heading_error_rad']:.2f} / "
                f"{r['true_turn_rad']:.2f} | {r['odometry_translation_error_m']:.3f} | "
                f"{r['contact_fraction']:.2f} | {r['collisions']} | {r['pushed_m']:.2f} | "
                f"{r.get('gate_rejected_fraction', math.nan):.3f} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Print the table and write it into ``FOLDER/README.md`` under a short header."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path, nargs="?")
    ap.add_argument("--diagnose", metavar="SCENARIO", help="per-robot diagnosis instead")
    ap.add_argument("--minutes", type=float, default=2.0, help="episode length (--diagnose)")
    ap.add_argument("--seed", type=int, default=0, help="seed (--diagnose)")
    ap.add_argument("--json", type=Path, help="write the diagnosis here (--diagnose)")
    ap.add_argument(
        "--check-sensors",
        metavar="SCENARIO",
        help="compare the MuJoCo range sensors and landmarks with the 2D core's instead",
    )
    ap.add_argument(
        "--contact-inflation",
        action="store_true",
        help="the baseline with contact_inflation on, as baseline-contact.yaml (--diagnose)",
    )
    ap.add_argument(
        "--coordination",
        metavar="FILE",
        help="the baseline's coordination file, e.g. baseline/coordination.yaml for the earlier "
        "queue-level one (--diagnose; default: the default controller's)",
    )
    args = ap.parse_args(argv)
    if args.check_sensors:
        if not args.minutes > 0:
            ap.error(f"--minutes must be positive, got {args.minutes}")
        d = sensor_check(args.check_sensors, args.minutes, args.seed)
        argv_s = " ".join(sys.argv[1:]) if argv is None else " ".join(argv)
        d["command"] = f"python -m train.benchmarks.sim_to_sim {argv_s}"
        if args.json is not None:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(d, indent=1) + "\n", encoding="utf-8")
        print(json.dumps(d, indent=1))
        return
    if args.diagnose:
        if not args.minutes > 0:
            ap.error(f"--minutes must be positive, got {args.minutes}")
        d = diagnose(
            args.diagnose, args.minutes, args.seed, args.contact_inflation, args.coordination
        )
        argv_s = " ".join(sys.argv[1:]) if argv is None else " ".join(argv)
        d["command"] = f"python -m train.benchmarks.sim_to_sim {argv_s}"
        if args.json is not None:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(d, indent=1) + "\n", encoding="utf-8")
        print(diagnosis_markdown(d))
        return
    if args.folder is None:
        ap.error("give a FOLDER of hhamr eval reports, or --diagnose SCENARIO")
    text = table(args.folder)
    head = (
        f"# Sim-to-sim: {args.folder.name}\n\nWritten by `python -m train.benchmarks.sim_to_sim "
        f"{args.folder}` from the `hhamr eval` reports below (each report gives its command, "
        "commit, controller configuration and the paired-design check). Bold: the paired "
        "difference's 95 % CI excludes 0.\n\n"
    )
    (args.folder / "README.md").write_text(head + text + "\n", encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main(sys.argv[1:])
