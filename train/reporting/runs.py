"""The trained runs behind an evaluation's controllers, as the report describes them.

Controllers built from training runs (run folders written by ``hhamr train``) are described by
:class:`RunInfo` (:func:`read_run_info`, read through
:class:`policies.learned.runfolder.RunFolder`): the training cost (timesteps, wall seconds,
command) and, when the evaluation scenario is not the training one, a ``generalisation:`` line
in the setup; their held-out evaluations during training (``evaluations.npz``) give the
"Learning curves" section and ``learning_curves.png``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from policies.learned.runfolder import LearningCurve, Manifest
from train.reporting.cells import fmt as _fmt

#: Scenario fields that do not change the world a run acts in (left out of the comparison of
#: the training and evaluation scenarios): the name (compared on its own), the free text and
#: the episode length (training and evaluation episodes may differ in length).
_SCENARIO_IGNORED = frozenset({"name", "description", "version", "control.max_cycles"})


@dataclass(frozen=True, slots=True)
class RunInfo:
    """A training run behind a controller, as the report describes it.

    Attributes:
        folder: The run folder, as given.
        controller: Label of the controller that uses it.
        name: Run name (manifest ``name``, else the folder's name).
        manifest: The run's manifest (kind, algorithm, timesteps, wall and imitation seconds,
            command, seed, the hand-crafted reference's return and what it is).
        trained_on: Training scenario, e.g. ``factory-4 (4 robots)``.
        generalisation: ``trained on X (N robots), evaluated on Y (M robots)`` when the
            evaluation scenario differs from the training one, else None.
        curve: The learning curve, None when ``evaluations.npz`` is missing or unreadable.
        curve_note: Why there is no curve.

    """

    folder: str
    controller: str
    name: str
    manifest: Manifest
    trained_on: str
    generalisation: str | None = None
    curve: LearningCurve | None = None
    curve_note: str = ""

    @property
    def cost(self) -> str:
        """``3,006,464 timesteps, 523.2 s wall (+ 12.3 s imitation)``."""
        m = self.manifest
        steps = "? timesteps" if m.timesteps is None else f"{m.timesteps:,} timesteps"
        text = f"{steps}, {_fmt(m.wall_seconds, '.1f')} s wall"
        if m.imitation_seconds is not None:
            text += f" (+ {_fmt(m.imitation_seconds, '.1f')} s imitation)"
        return text


def _leaves(value: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for k, v in value.items():
            out.update(_leaves(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    return {prefix: value}


def scenario_differences(trained: Mapping[str, Any], evaluated: Mapping[str, Any]) -> list[str]:
    """Dotted fields where two scenarios (``Scenario.to_dict()`` data) differ.

    Lists (docks, obstacles, ...) are compared whole; the name, description, version and
    episode length are left out (:data:`_SCENARIO_IGNORED`).

    Args:
        trained: The training scenario (a run's ``scenario.yaml``).
        evaluated: The evaluation scenario.

    Returns:
        The differing fields, sorted (``robots.count``, ``docks``, ...).

    """
    a, b = _leaves(_with_defaults(trained)), _leaves(_with_defaults(evaluated))
    keys = (a.keys() | b.keys()) - _SCENARIO_IGNORED
    return sorted(k for k in keys if a.get(k) != b.get(k))


def _with_defaults(doc: Mapping[str, Any]) -> Mapping[str, Any]:
    """``doc`` with the scenario fields added since it was written at their defaults.

    A run folder's ``scenario.yaml`` written before a field existed (``physics``, a robot
    type's ``body``, ...) trained with that field's default, so it does not differ there; a
    document the current schema refuses is compared as it is.
    """
    from hhamr_env.warehouse.scenario import Scenario

    try:
        return Scenario.model_validate(dict(doc)).to_dict()
    except (ValueError, TypeError):
        return doc


def read_run_info(
    folder: str | os.PathLike[str],
    controller: str,
    evaluated_on: Mapping[str, Any] | None = None,
) -> RunInfo:
    """Describe run folder ``folder`` (manifest, training scenario, ``evaluations.npz``).

    Args:
        folder: The run folder (``run.yaml``, ``scenario.yaml``, ``evaluations.npz``).
        controller: Label of the controller that uses it.
        evaluated_on: The evaluation scenario as ``Scenario.to_dict()`` data; when given and
            different from the training scenario (another name, another number of robots, or
            other settings, which are listed when the name is the same)
            :attr:`RunInfo.generalisation` says so.

    Returns:
        The :class:`RunInfo`; a missing or unreadable ``evaluations.npz`` gives no curve and a
        note, not an error.

    """
    from policies.learned.runfolder import RunFolder

    p = Path(folder)
    run = RunFolder(p)
    m = run.describe()
    sc = run.scenario_doc()
    # a scenario.yaml edited after training does not describe the training scenario
    edited = "scenario.yaml" in run.edited_files(m)
    if edited:
        sc = {}
    robots = sc.get("robots") if isinstance(sc.get("robots"), dict) else {}
    n_trained = robots.get("count") if isinstance(robots, dict) else None
    name_trained = str(sc.get("name") or m.scenario or "?")

    def describe(name: str, n: Any) -> str:
        return f"{name} ({n if isinstance(n, int) else '?'} robots)"

    trained_on = describe(name_trained, n_trained)
    if edited:
        trained_on += "; its scenario.yaml was edited after training (digest in run.yaml differs)"
    generalisation = None
    if evaluated_on is not None:
        name_eval = str(evaluated_on.get("name", "?"))
        n_eval = (evaluated_on.get("robots") or {}).get("count")
        diffs = scenario_differences(sc, evaluated_on) if sc else []
        if name_eval != name_trained or n_eval != n_trained or diffs:
            generalisation = f"trained on {trained_on}, evaluated on {describe(name_eval, n_eval)}"
            other = [d for d in diffs if d != "robots.count"]
            if other and name_eval == name_trained:
                shown = ", ".join(f"`{d}`" for d in other[:6])
                more = f" and {len(other) - 6} more" if len(other) > 6 else ""
                generalisation += f"; other settings differ: {shown}{more}"
    curve: LearningCurve | None = None
    note = ""
    try:
        curve = run.learning_curve()
    except ValueError as exc:
        note = f"evaluations.npz unusable: {exc}"
    else:
        if curve is None and (p / "selection.npz").is_file():
            note = "checkpoint selection instead of SB3's periodic evaluation (selection.npz)"
        elif curve is None:
            note = "no evaluations.npz (the run made no periodic evaluation)"
    return RunInfo(
        folder=str(folder),
        controller=controller,
        name=m.name or p.name,
        manifest=m,
        trained_on=trained_on,
        generalisation=generalisation,
        curve=curve,
        curve_note=note,
    )


def unique_runs(runs: Sequence[RunInfo]) -> list[tuple[RunInfo, list[str]]]:
    """Each run folder once (first occurrence), with the labels of every controller using it."""
    out: dict[str, tuple[RunInfo, list[str]]] = {}
    for r in runs:
        key = str(Path(r.folder).expanduser().resolve())
        if key in out:
            if r.controller not in out[key][1]:
                out[key][1].append(r.controller)
        else:
            out[key] = (r, [r.controller])
    return list(out.values())
