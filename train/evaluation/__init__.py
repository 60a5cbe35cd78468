"""The evaluation harness behind :mod:`train.eval` (``hhamr eval``), split by role.

* :mod:`.spec`: controller specs and their factories;
* :mod:`.presets`: preset files;
* :mod:`.plan`: the checked plan;
* :mod:`.running`: the batched episodes and their metrics;
* :mod:`.results`: ``results.csv``, ``report.md`` and the plots;
* :mod:`.summary`: the table the command prints.

Import the public names from :mod:`train.eval`.
"""
