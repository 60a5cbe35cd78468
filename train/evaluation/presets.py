"""Evaluation presets (``configs/eval/*.yaml``, ``hhamr eval --preset``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import Field, ValidationError

from hhamr_arch.util.models import StrictFiniteMutableModel
from train.evaluation.spec import ControllerSpec, EvalConfigError, parse_controller_spec

# ----------------------------------------------------------------------------------------------
# presets


def _yaml_inline(value: Any) -> str:
    """Write a value as one line of YAML (``false``, ``[0.1, 0.2]``, ``softmax``)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=10_000).strip()
    return text.removesuffix("...").strip()


class PresetController(StrictFiniteMutableModel):
    """A controller of a preset, as a mapping (the other form is a CLI spec string).

    Attributes:
        label: Name in the report (default: the spec built from ``controller`` and ``kwargs``).
        controller: Registered controller name, run folder, or two run folders joined by ``+``
            (a combined controller).
        kwargs: Keyword overrides of the controller (YAML values).
        physics: Physics core of its episodes (``2d`` or ``mujoco``; default: the one named
            in ``controller`` with ``@``, else 2d).
        method: The method it belongs to (:mod:`train.stats`): controllers that are training
            seeds of one learned piece share a method; default: a method of its own, named by
            its label.

    """

    label: str | None = None
    controller: str = Field(min_length=1)
    kwargs: dict[str, Any] = Field(default_factory=dict)
    physics: Literal["2d", "mujoco"] | None = None
    method: str | None = Field(default=None, min_length=1)

    def to_spec(self) -> ControllerSpec:
        """Return the equivalent :class:`ControllerSpec`."""
        base = parse_controller_spec(self.controller)
        if self.physics and base.physics and self.physics != base.physics:
            raise EvalConfigError(
                f"controller {self.controller!r} names physics {base.physics!r} but its "
                f"'physics' field says {self.physics!r}; give it in one place"
            )
        physics = self.physics or base.physics
        text = self.controller if physics is None or base.physics else f"{base.spec}@{physics}"
        if self.kwargs:
            text += ":" + ",".join(f"{k}={_yaml_inline(v)}" for k, v in self.kwargs.items())
        return ControllerSpec(
            self.label or text,
            text,
            name=base.name,
            run=base.run,
            kwargs={**base.kwargs, **self.kwargs},
            combined=base.combined,
            physics=physics,
            method=self.method,
        )


class EvalPreset(StrictFiniteMutableModel):
    """An evaluation preset (``configs/eval/*.yaml``).

    When a controller has a ``method``, ``hhamr eval`` writes ``summary.json``
    (:func:`train.stats.method_summary`) on the ``headline`` metric, which must then be given.

    Attributes:
        description: What the comparison is about (shown at the top of the report).
        scenario: Scenario preset or YAML path (the command line's ``--scenario`` wins).
        seeds: Episodes per controller.
        minutes: Simulated minutes per episode.
        seed: Batch seed.
        overrides: Scenario overrides ``{key: value}`` (like ``--set``; the command line's win).
        physics: Physics of every controller without its own (``2d`` or ``mujoco``; like
            ``--physics``, which wins; default: the scenario's ``physics`` field, 2d).
        controllers: Controllers, the reference first: CLI spec strings (``label=spec``) or
            mappings with ``label``, ``controller``, ``kwargs``, ``physics`` and ``method``.
        headline: The headline metric (a metric of the report, e.g. ``throughput_per_hour``),
            named once here: the report states it, and ``summary.json`` is about it.
        reference_method: The method the others are compared with in ``summary.json``
            (default: the first controller's).

    """

    description: str = ""
    scenario: str | None = None
    seeds: int | None = Field(default=None, ge=1)
    minutes: float | None = Field(default=None, gt=0.0)
    seed: int | None = Field(default=None, ge=0)
    overrides: dict[str, Any] = Field(default_factory=dict)
    physics: Literal["2d", "mujoco"] | None = None
    controllers: list[str | PresetController] = Field(min_length=1)
    headline: str | None = None
    reference_method: str | None = Field(default=None, min_length=1)

    def controller_specs(self, source: str = "preset") -> list[ControllerSpec]:
        """Return the controllers as :class:`ControllerSpec` (syntax checked).

        Raises:
            EvalConfigError: Naming the preset and the entry when an entry is malformed.

        """
        out = []
        for i, c in enumerate(self.controllers):
            try:
                out.append(parse_controller_spec(c) if isinstance(c, str) else c.to_spec())
            except EvalConfigError as exc:
                raise EvalConfigError(f"{source}: controllers[{i}]: {exc}") from None
        return out


def resolve_preset_path(path: str | os.PathLike[str]) -> Path:
    """Find a preset: the path as given, else a shipped one (``ablations`` or ``ablations.yaml``).

    Raises:
        EvalConfigError: If neither exists (the message lists the shipped presets).

    """
    from hhamr_arch.util.shipped import shipped_yaml

    return shipped_yaml(Path(path), "eval", what="eval preset", error=EvalConfigError)


def load_preset(path: str | os.PathLike[str]) -> EvalPreset:
    """Load and validate a preset.

    Args:
        path: YAML file, or the name of a shipped preset.

    Returns:
        The validated preset.

    Raises:
        EvalConfigError: Naming the file and the field when the preset is invalid.

    """
    p = resolve_preset_path(path)
    from hhamr_arch.errors import nonfinite_issues
    from hhamr_arch.yamlio import YamlError, load_yaml

    try:  # the project's one YAML reader: duplicate keys refused, line and column named
        data = load_yaml(p, what="eval preset", allow_empty=True)
    except YamlError as exc:
        raise EvalConfigError(str(exc)) from None
    if bad := nonfinite_issues(data):
        raise EvalConfigError("\n".join(f"{p}: {issue}" for issue in bad))
    if not isinstance(data, dict):
        raise EvalConfigError(
            f"preset {p}: must be a mapping with a 'controllers' list (fields: "
            f"{', '.join(EvalPreset.model_fields)})"
        )
    try:
        preset = EvalPreset.model_validate(data)
    except ValidationError as exc:
        msgs = []
        for e in exc.errors():
            loc = ".".join(str(x) for x in e["loc"] if x not in ("str", "PresetController"))
            msgs.append(f"{loc or '(top)'}: {e['msg']}")
        allowed = ", ".join(EvalPreset.model_fields)
        ctl = ", ".join(PresetController.model_fields)
        raise EvalConfigError(
            f"preset {p}: {'; '.join(dict.fromkeys(msgs))} (preset fields: {allowed}; a "
            f"controller is a spec string 'label=name:key=value' or a mapping with {ctl})"
        ) from None
    check_methods(preset, str(p))
    return preset


def check_methods(preset: EvalPreset, source: str = "preset") -> None:
    """Check a preset's ``headline``, ``method`` labels and ``reference_method`` together.

    Raises:
        EvalConfigError: For an unknown headline metric, methods without a headline, or a
            reference method that no controller has (each message names the field).

    """
    from train.reporting.stats import REPORT_METRICS

    specs = preset.controller_specs(source)
    known = [m.name for m in REPORT_METRICS]
    if preset.headline is not None and preset.headline not in known:
        raise EvalConfigError(
            f"{source}: headline: unknown metric {preset.headline!r}; choose one of {known}"
        )
    methods = [s.method or s.label for s in specs]
    if any(s.method for s in specs) and preset.headline is None:
        raise EvalConfigError(
            f"{source}: controllers have a 'method' but the preset names no 'headline' "
            "(the metric summary.json compares the methods on), e.g. headline: "
            "throughput_per_hour"
        )
    if preset.reference_method is not None and preset.reference_method not in methods:
        raise EvalConfigError(
            f"{source}: reference_method: {preset.reference_method!r} is no controller's "
            f"method; the methods are {list(dict.fromkeys(methods))}"
        )
