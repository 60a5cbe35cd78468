"""The checked plan of an evaluation (:func:`plan_eval`): nothing runs, nothing is written."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypedDict

import numpy as np

from train.evaluation.presets import EvalPreset, check_methods, load_preset, resolve_preset_path
from train.evaluation.spec import ControllerSpec, EvalConfigError, _resolve, parse_controller_spec
from train.outputs import (
    OutputError,
    check_output_dir,
)

#: Default number of episodes (seeds) per controller.
DEFAULT_SEEDS = 20
# ----------------------------------------------------------------------------------------------
# the plan


@dataclass(slots=True)
class EvalPlan:
    """A checked evaluation: everything :func:`run_plan` needs.

    Attributes:
        scenario: The validated scenario (overrides applied).
        scenario_arg: The scenario as asked for (name or path).
        controllers: The controllers, reference first.
        factories: Their factories, in the same order.
        seeds: Episodes per controller.
        seed: Batch seed.
        steps: Control steps per episode.
        minutes: Simulated minutes per episode.
        overrides: Scenario overrides.
        out: Output folder.
        preset: Preset file, if one was used.
        description: Preset description.
        headline: The preset's headline metric, or None.
        reference_method: The reference method of ``summary.json`` (None: the first
            controller's).

    """

    scenario: Any
    scenario_arg: str
    controllers: list[ControllerSpec]
    factories: list[Callable[..., Any]]
    seeds: int
    seed: int
    steps: int
    minutes: float
    overrides: dict[str, Any]
    out: Path
    preset: str | None = None
    description: str = ""
    headline: str | None = None
    reference_method: str | None = None

    @property
    def methods(self) -> dict[str, list[str]]:
        """``{method: [controller labels]}`` in order, or ``{}`` when no controller has one.

        A controller without a ``method`` is a method of its own, named by its label.
        """
        if not any(s.method for s in self.controllers):
            return {}
        out: dict[str, list[str]] = {}
        for s in self.controllers:
            out.setdefault(s.method or s.label, []).append(s.label)
        return out


def _positive_int(name: str, v: Any, minimum: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < minimum:
        raise EvalConfigError(f"{name} must be an integer >= {minimum}, got {v!r}")
    return int(v)


class PlanOptions(TypedDict, total=False):
    """The keyword options of :func:`plan_eval`, which :func:`train.eval.evaluate` passes on."""

    seeds: int | None
    minutes: float | None
    seed: int | None
    overrides: Mapping[str, Any] | None
    out: str | os.PathLike[str] | None
    preset: str | os.PathLike[str] | EvalPreset | None
    trust_run_folders: bool


def plan_eval(
    scenario: str | os.PathLike[str] | None = None,
    controllers: Sequence[str | ControllerSpec] = (),
    *,
    seeds: int | None = None,
    minutes: float | None = None,
    seed: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    out: str | os.PathLike[str] | None = None,
    preset: str | os.PathLike[str] | EvalPreset | None = None,
    trust_run_folders: bool = False,
) -> EvalPlan:
    """Check an evaluation and resolve everything it needs; nothing runs and nothing is written.

    Arguments left None come from the preset, else the defaults: scenario ``factory-4``,
    ``DEFAULT_SEEDS`` seeds, the scenario's episode length, batch seed 0, output folder
    ``out/eval-<scenario name>``.

    Args:
        scenario: Scenario preset name or YAML path.
        controllers: Specs (strings or :class:`ControllerSpec`), appended after the preset's.
        seeds: Episodes per controller (>= 1).
        minutes: Simulated minutes per episode (> 0).
        seed: Batch seed (>= 0).
        overrides: Scenario overrides (applied over the preset's).
        out: Output folder.
        preset: Preset file, shipped preset name or :class:`EvalPreset`.
        trust_run_folders: Load run folders of the old format with Stable-Baselines3's
            pickle-based load (runs any code their pickles carry; warns). See
            docs/security.md.

    Returns:
        The :class:`EvalPlan`.

    Raises:
        EvalConfigError: For a bad preset, scenario, override, spec (unknown controller, bad key
            or value, run folder without support), duplicate labels, or a bad number.

    """
    import hhamr_env

    pre: EvalPreset | None = None
    preset_name: str | None = None
    if isinstance(preset, EvalPreset):
        pre = preset
    elif preset is not None:
        preset_name = str(resolve_preset_path(preset))
        pre = load_preset(preset_name)
    specs: list[ControllerSpec] = []
    if pre is not None:
        check_methods(pre, preset_name or "preset")
        specs += pre.controller_specs(preset_name or "preset")
    specs += [parse_controller_spec(c) if isinstance(c, str) else c for c in controllers]
    if not specs:
        raise EvalConfigError(
            "no controllers to evaluate; give --controllers SPEC [SPEC ...] (e.g. baseline "
            "nofat=baseline:fatigue=false) or --preset configs/eval/ablations.yaml"
        )
    labels = [s.label for s in specs]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        raise EvalConfigError(
            f"controller labels must be unique, {dup} appear more than once; name them with "
            f"LABEL=SPEC (e.g. nofat=baseline:fatigue=false)"
        )
    scen = str(scenario if scenario is not None else (pre.scenario if pre else None) or "factory-4")
    n_seeds = seeds if seeds is not None else (pre.seeds if pre and pre.seeds else DEFAULT_SEEDS)
    n_seeds = _positive_int("seeds", n_seeds, 1)
    batch_seed = _positive_int(
        "seed", seed if seed is not None else (pre.seed if pre and pre.seed is not None else 0), 0
    )
    mins = minutes if minutes is not None else (pre.minutes if pre else None)
    ovr = {**(pre.overrides if pre else {}), **dict(overrides or {})}
    if pre is not None and pre.physics is not None:
        ovr.setdefault("physics", pre.physics)  # the scenario's physics, as --physics sets it
    try:
        sc = hhamr_env.load_scenario(scen, **ovr)
    except ValueError as exc:
        raise EvalConfigError(str(exc)) from exc
    dt = float(sc.control.dt)
    if mins is None:
        steps = int(sc.control.max_cycles)
        mins = steps * dt / 60.0
    else:
        if isinstance(mins, bool) or not isinstance(mins, int | float) or not mins > 0:
            raise EvalConfigError(f"minutes must be a number > 0, got {mins!r}")
        if not math.isfinite(mins):
            raise EvalConfigError(f"minutes must be finite, got {mins!r}")
        steps = max(1, round(float(mins) * 60.0 / dt))
        from hhamr_env.warehouse.scenario import MAX_CYCLES

        if steps > MAX_CYCLES:
            raise EvalConfigError(
                f"minutes {mins:g} give {steps:,} steps of {dt:g} s; episodes are limited to "
                f"{MAX_CYCLES:,} steps ({MAX_CYCLES * dt / 60.0:g} minutes at this dt)"
            )
    factories = [_resolve(s, sc, trust_run_folders) for s in specs]
    folder = Path(out) if out is not None else Path("out") / f"eval-{sc.name}"
    try:
        check_output_dir(folder, "--out")
    except OutputError as exc:
        raise EvalConfigError(str(exc)) from None
    return EvalPlan(
        scenario=sc,
        scenario_arg=scen,
        controllers=specs,
        factories=factories,
        seeds=n_seeds,
        seed=batch_seed,
        steps=steps,
        minutes=float(mins),
        overrides=ovr,
        out=folder,
        preset=preset_name,
        description=pre.description if pre else "",
        headline=pre.headline if pre else None,
        reference_method=pre.reference_method if pre else None,
    )
