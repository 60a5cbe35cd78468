"""YAML presets shipped with hhamr: scenarios, controllers, training and evaluation presets.

The folder installs as the data package ``hhamr_configs`` (``setup.py`` maps it; no generic
top-level ``configs`` module lands in site-packages). Find a shipped file with
:func:`hhamr_arch.util.shipped.shipped_yaml` (a name or a path, with an error listing the
shipped names) or :func:`hhamr_arch.util.shipped.shipped_path`.
"""
