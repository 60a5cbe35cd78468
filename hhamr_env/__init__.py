"""hhamr_env: the multi-robot warehouse of the paper's use case.

Contains the scenario model, the batched physics core, the PettingZoo and
Gymnasium APIs and rendering. It contains no controller logic and never
imports torch.
"""

from __future__ import annotations

__version__ = "0.1.0"
