"""hhamr_arch: the hierarchical hybrid architecture for mission-oriented robot control.

Robot-API independent and simulator free: this package imports nothing from
``hhamr_env`` and never imports torch. Every quantity in the hot path is an
array with leading axes ``(n_envs, n_robots)``.
"""

from __future__ import annotations

__version__ = "0.1.0"
