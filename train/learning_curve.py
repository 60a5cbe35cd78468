"""A run folder's learning curve as a shipped artefact: ``curve.csv``, ``learning-curve.png``.

::

    python -m train.learning_curve runs/tiny-dense-end-to-end-s0 --out docs/results/tiny-dense

reads the run's held-out evaluations (``evaluations.npz``, SB3's ``EvalCallback`` format, read
by :func:`policies.learned.runfolder.load_learning_curve`) and, where TensorBoard logs are
there, its training return (``rollout/ep_rew_mean``, the mean return of the last 100 training
episodes); writes both as one CSV (one row per logged step, empty where a column has no value
at that step) and a plot, and prints the held-out return at each evaluation. A run still
training can be read: what it has written so far is the curve so far.

A run trained with checkpoint selection on a metric (``eval.select_on``, :mod:`train.selection`)
has ``selection.npz`` instead: the metric per warehouse episode at each round, and the
hand-crafted controller's on the same episodes. Its rounds become the columns ``select_mean``
and ``select_std`` of the CSV and a panel of the plot with the reference as a dashed line
(a run folder without the file gives the CSV and plot as before).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["main", "read_training_return", "write_learning_curve"]


def read_training_return(folder: Path) -> tuple[list[int], list[float]]:
    """Return the steps and values of ``rollout/ep_rew_mean`` in the run's TensorBoard logs."""
    try:
        from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    except ImportError:  # tensorboard is optional: the curve has its held-out part only
        return [], []
    steps: dict[int, float] = {}
    for events in sorted(folder.glob("tb/*/events.out.tfevents.*")):
        acc = EventAccumulator(str(events))
        acc.Reload()
        if "rollout/ep_rew_mean" in acc.Tags().get("scalars", []):
            for ev in acc.Scalars("rollout/ep_rew_mean"):
                steps[int(ev.step)] = float(ev.value)
    keys = sorted(steps)
    return keys, [steps[k] for k in keys]


def write_learning_curve(folder: str | Path, out: str | Path) -> list[str]:
    """Write ``curve.csv`` and ``learning-curve.png`` of run folder ``folder`` into ``out``.

    Returns:
        One line per held-out evaluation (``steps: mean ± std over N episodes``), then one
        per selection round (``steps: METRIC mean ± std over N warehouse episodes``).

    Raises:
        FileNotFoundError: If the run has neither ``evaluations.npz`` nor ``selection.npz``.

    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from policies.learned.runfolder import load_learning_curve
    from train.outputs import savefig_atomic, write_csv_atomic
    from train.selection import SELECTION_FILE, load_selection

    folder, out = Path(folder), Path(out)
    npz = folder / "evaluations.npz"
    sel_path = folder / SELECTION_FILE
    if not npz.is_file() and not sel_path.is_file():
        raise FileNotFoundError(f"{npz}: no held-out evaluation written yet")
    curve = load_learning_curve(npz) if npz.is_file() else None
    sel = load_selection(sel_path) if sel_path.is_file() else None
    train_steps, train_ret = read_training_return(folder)
    rows: dict[int, dict[str, object]] = {}
    if curve is not None:
        for t, m, s in zip(curve.timesteps, curve.mean, curve.std, strict=True):
            rows.setdefault(int(t), {"timesteps": int(t)}).update(
                eval_mean=round(float(m), 4), eval_std=round(float(s), 4)
            )
    for t, r in zip(train_steps, train_ret, strict=True):
        rows.setdefault(t, {"timesteps": t})["train_ep_rew_mean"] = round(r, 4)
    fields = ["timesteps", "eval_mean", "eval_std", "train_ep_rew_mean"]
    if sel is not None:
        for t, m, s in zip(sel.timesteps, sel.mean, sel.std, strict=True):
            rows.setdefault(int(t), {"timesteps": int(t)}).update(
                select_mean=round(float(m), 4), select_std=round(float(s), 4)
            )
        fields += ["select_mean", "select_std"]
    out.mkdir(parents=True, exist_ok=True)
    write_csv_atomic(out / "curve.csv", [rows[k] for k in sorted(rows)], fields)
    panels = 1 + (sel is not None and (curve is not None or bool(train_steps)))
    fig, axes = plt.subplots(panels, 1, figsize=(6.4, 3.6 * panels), squeeze=False)
    ax = axes[0, 0]
    if curve is not None or train_steps or sel is None:
        if train_steps:
            ax.plot(train_steps, train_ret, color="0.6", lw=1, label="training episodes (last 100)")
        if curve is not None:
            ax.errorbar(
                curve.timesteps,
                curve.mean,
                yerr=curve.std,
                marker="o",
                capsize=3,
                label=f"held-out evaluation ({curve.n_episodes} episodes, ± std)",
            )
        ax.set_xlabel("timesteps")
        ax.set_ylabel("episode return")
        ax.set_title(f"{folder.name}: learning curve")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
        ax = axes[-1, 0]
    if sel is not None:
        ax.errorbar(
            sel.timesteps,
            sel.mean,
            yerr=sel.std,
            marker="o",
            capsize=3,
            label=f"validation ({sel.n_episodes} warehouse episodes, ± std)",
        )
        if sel.reference.size:
            ax.axhline(
                float(sel.reference.mean()), color="0.3", ls="--", lw=1, label="hand-crafted"
            )
        if sel.timesteps.size:
            b = sel.best
            ax.plot([sel.timesteps[b]], [sel.mean[b]], "r*", ms=12, label="selected (best_model)")
        ax.set_xlabel("timesteps")
        ax.set_ylabel(sel.metric)
        ax.set_title(f"{folder.name}\ncheckpoint selection on {sel.metric}", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    savefig_atomic(fig, out / "learning-curve.png", dpi=110)
    plt.close(fig)
    lines: list[str] = []
    if curve is not None:
        n = curve.n_episodes
        lines += [
            f"{int(t)} steps: {m:.3f} ± {s:.3f} over {n} episodes"
            for t, m, s in zip(curve.timesteps, curve.mean, np.asarray(curve.std), strict=True)
        ]
    if sel is not None:
        n = sel.n_episodes
        lines += [
            f"{int(t)} steps: {sel.metric} {m:.3f} ± {s:.3f} over {n} warehouse episodes"
            for t, m, s in zip(sel.timesteps, sel.mean, sel.std, strict=True)
        ]
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``python -m train.learning_curve RUN --out DIR``."""
    parser = argparse.ArgumentParser(prog="python -m train.learning_curve", description=__doc__)
    parser.add_argument("run", type=Path, help="run folder (hhamr train's --out/<name>)")
    parser.add_argument("--out", type=Path, required=True, help="folder for the CSV and PNG")
    args = parser.parse_args(argv)
    try:
        lines = write_learning_curve(args.run, args.out)
    except FileNotFoundError as exc:
        parser.exit(2, f"error: {exc}\n")
    print("\n".join(lines))
    print(f"written: {args.out / 'curve.csv'}, {args.out / 'learning-curve.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
