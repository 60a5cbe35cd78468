"""Former name of :mod:`hhamr_arch.basic_behaviours` (the behaviours) and of the demo helpers.

Kept so that controller files written before the rename still load: their ``imports:`` name
``hhamr_arch.examples``, among them the controller copies inside the shipped run folders
(``docs/results/runs/*/controller``), whose checksums the run folders record. New files name
``hhamr_arch.basic_behaviours``; the demo helpers live in :mod:`hhamr_arch.demo`. Importing this
module registers the same behaviour classes (no second registration).
"""

from __future__ import annotations

from hhamr_arch.basic_behaviours import AvoidObstacle, SeekGoal, SetGripper, Stop, Wander
from hhamr_arch.demo import example_controller_path, run_demo

__all__ = [
    "AvoidObstacle",
    "SeekGoal",
    "SetGripper",
    "Stop",
    "Wander",
    "example_controller_path",
    "run_demo",
]
