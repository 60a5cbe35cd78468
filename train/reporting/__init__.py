"""The evaluation report (``report.md`` and its PNGs), split by role.

* :mod:`.stats`: the metrics reported and their statistics (means, IQMs, bootstrap CIs, paired
  differences);
* :mod:`.plots`: one PNG per metric and the learning curves of trained runs;
* :mod:`.runs`: the trained runs behind the controllers (read through
  :class:`policies.learned.runfolder.RunFolder`);
* :mod:`.markdown`: the text of ``report.md``.

:mod:`train.report` re-exports the public names of all four.
"""
