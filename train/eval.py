r"""The evaluation harness (``hhamr eval``): controllers compared on the same seeds, with a report.

::

    hhamr eval --scenario factory-4 --controllers baseline nofat=baseline:fatigue=false \\
        --seeds 20 --minutes 30
    hhamr eval --scenario factory-4 --preset configs/eval/ablations.yaml --seeds 10

or from a script::

    from train.eval import evaluate
    result = evaluate("tiny", ["idle", "random"], seeds=2, minutes=0.5, out="out/eval-tiny")

**Controllers** are given as ``[LABEL=]SPEC`` (:func:`parse_controller_spec`):

* ``NAME[:key=value,...]``: a controller of :mod:`policies.registry` with keyword overrides
  whose values are read as YAML (``baseline``, ``baseline:fatigue=false``,
  ``baseline:composition=winner_take_all``, ``baseline:start_pose_std=[0.1,0.1,0.05]``,
  ``learned-combined:motivation=runs/m,tactic=runs/t``);
* a path to a run folder (``runs/<name>/``, anything with a ``/``), resolved by
  ``policies.registry.load_run(path)``, which returns a controller factory called as
  ``factory(scenario, n_envs, **overrides)`` like a registered controller (a folder that does
  not exist or does not load is refused with a message);
* two run folders joined by ``+``, one motivation run and one tactic run in any order
  (``both=runs/motivation-x+runs/tactic-y``): both learned pieces together
  (:class:`~policies.learned.controllers.LearnedCombinedController`, built by
  ``policies.registry.load_combined``; the tactic run's controller config is used). Two runs
  of the same kind, an end-to-end run, more or fewer than two folders and runs trained on
  different scenarios are refused with what to change.

A run folder or a pair may end with ``:key=value,...`` overrides of the baseline controller
config, as a registered controller; ``config=FILE`` runs the policy inside another baseline
controller config than the folder's ``controller/`` (for a folder written by a version that
wrote only the fields it set: a later version fills the rest with its own defaults, so give the
config that reproduces the run's controller, as ``configs/eval/learned-study.yaml`` does).

The label (default: the spec itself) names the controller in the tables, plots and CSV. Every
spec is checked before anything runs: unknown controllers, bad keys and bad values are refused
with what is allowed, by building each controller for a single env and running one step.

**Generalisation.** Run folders may be evaluated on a scenario they were not trained on: another
preset (``--scenario hetero-6``) or scenario overrides (``--set n_robots=6``; every override is
validated by :func:`hhamr_env.load_scenario` and recorded in the report's setup and command).
A motivation policy is per robot and its observation depends only on the controller config, so
it runs on any team size; a tactic policy is fixed to its team size, and a scenario with
another one is refused before anything runs with a one-line error naming the controller spec.
The report's setup says, for every run whose training scenario (name, robots or settings)
differs from the evaluation scenario, ``generalisation: trained on X (N robots), evaluated on Y
(M robots)``.

**Paired design.** Each controller runs all episodes as one batch: a
:class:`~hhamr_env.warehouse.core.WarehouseCore` with ``n_envs = seeds``, ``seed = seed`` and
``auto_reset=False`` (episode ``i`` is env ``i``). The core draws its random numbers (initial
world, start-pose noise, sensor noise, freight arrival phases, arrival counts and types) from
one generator in an order that does not depend on the actions: every step draws the same
numbers whatever the robots do, and no episode ends before the time limit (battery run-outs
terminate robots, not episodes). So for the same ``seed`` every controller sees the same
initial worlds and the same freight arrivals; only what the robots do differs. The harness
checks this while it runs: a digest of each env's initial world and of its arrivals and
arrival phases at every step (the ``world_digest`` column; freight offered at a dock, whether
the queue admitted it or was full) must be equal across controllers,
and the report says whether it was. The controller is seeded with
:func:`train.run.controller_seed` of the batch seed (a stream independent of the env's).
Note that env ``i`` of a batch is not the episode :func:`train.run.run_episodes` runs with
seed ``seed + i``: the batch shares one stream, so a batch's worlds depend on its size.

**Metrics** per episode come from :meth:`WarehouseCore.episode_metrics` and the batched
:class:`train.metrics.MetricsRecorder` (definitions in :mod:`train.metrics`); statistics,
tables and plots from :mod:`train.report`.

**Outputs** (``--out``, default ``out/eval-<scenario>/``): ``results.csv`` (one row per
controller x episode), ``report.md``, one ``<metric>.png`` per metric and, when a controller is
built from training runs, ``learning_curves.png`` (the runs' held-out evaluations, see
:func:`train.report.plot_learning_curves`; the report also gives each run's training cost).
The output folder is checked before anything runs (``--out PATH: cannot write in ...; choose a
writable path``, :mod:`train.outputs`). Nothing is written until every episode has run; all
files are rendered into a temporary folder inside the output folder and then renamed into
place, so an error never leaves a partial report.

**Ctrl-C** (:class:`EvalInterrupted`): the controllers run one after another, each as one batch
of all its episodes, so what has finished at a Ctrl-C is every episode of the controllers
before the current one. Those are written (``results.csv`` with their rows, ``report.md``
saying in its setup that the evaluation was interrupted and which controllers are missing, the
plots), the command says what it wrote and exits with 130. If no controller had finished,
nothing is written.

**Presets** (``--preset``, e.g. ``configs/eval/ablations.yaml``) list controllers and may set
the scenario, seeds, minutes, batch seed and scenario overrides (:class:`EvalPreset`); options
given on the command line win, and controllers given with ``--controllers`` are appended after
the preset's.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Unpack

from train.evaluation.plan import DEFAULT_SEEDS, EvalPlan, PlanOptions, plan_eval
from train.evaluation.presets import EvalPreset, PresetController, load_preset, resolve_preset_path
from train.evaluation.results import (
    CSV_COLUMNS,
    read_results_csv,
    write_outputs,
    write_results_csv,
)
from train.evaluation.running import (
    ControllerRun,
    EvalInterrupted,
    EvalResult,
    run_controller,
    run_plan,
)
from train.evaluation.spec import ControllerSpec, EvalConfigError, parse_controller_spec

__all__ = [
    "CSV_COLUMNS",
    "DEFAULT_SEEDS",
    "ControllerRun",
    "ControllerSpec",
    "EvalConfigError",
    "EvalInterrupted",
    "EvalPlan",
    "EvalPreset",
    "EvalResult",
    "PlanOptions",
    "PresetController",
    "evaluate",
    "load_preset",
    "parse_controller_spec",
    "plan_eval",
    "read_results_csv",
    "resolve_preset_path",
    "run_controller",
    "run_plan",
    "write_outputs",
    "write_results_csv",
]


def evaluate(
    scenario: str | os.PathLike[str] | None = None,
    controllers: Sequence[str | ControllerSpec] = (),
    *,
    progress: bool = False,
    command: str | None = None,
    **options: Unpack[PlanOptions],
) -> EvalResult:
    """Check, run and write an evaluation (plan_eval, run_plan, then write_outputs).

    Args:
        scenario: Scenario preset name or YAML path.
        controllers: Controller specs.
        progress: Show a progress bar.
        command: Command line recorded in the report.
        **options: The options of :func:`plan_eval`: ``seeds``, ``minutes``, ``seed``,
            ``overrides``, ``out``, ``preset``, ``trust_run_folders``.

    Returns:
        The :class:`EvalResult`, with the files written.

    Raises:
        EvalConfigError: Before anything runs, for any bad argument (an output folder that
            cannot be written included).
        EvalInterrupted: On Ctrl-C, after writing what finished (see :func:`write_outputs`;
            nothing when no controller had finished); ``exc.result.files`` lists the files.

    """
    plan = plan_eval(scenario, controllers, **options)
    try:
        result = run_plan(plan, progress=progress)
    except EvalInterrupted as exc:
        if exc.result.runs:
            write_outputs(exc.result, command)
        raise
    write_outputs(result, command)
    return result
