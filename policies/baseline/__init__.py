"""The paper's hand-crafted warehouse controller, the baseline of every comparison."""

from __future__ import annotations

import policies.baseline.behaviours  # noqa: F401  (registers the warehouse behaviours)
from policies.baseline.controller import Actuation, BaselineConfig, BaselineController
from policies.baseline.perception import Perception, RawPercepts

__all__ = ["Actuation", "BaselineConfig", "BaselineController", "Perception", "RawPercepts"]
