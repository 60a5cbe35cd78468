"""The evaluation report (``report.md`` and its PNGs), split by role.

* :mod:`.stats`: the metrics reported and their statistics (means, IQMs, bootstrap CIs, paired
  differences);
* :mod:`.plots`: one PNG per metric and the learning curves of trained runs;
* :mod:`.runs`: the trained runs behind the controllers (read through
  :class:`policies.learned.runfolder.RunFolder`);
* :mod:`.markdown`: the text of ``report.md``;
* :mod:`.study`: the study's combined summary (``docs/results/learned-study/summary.json``)
  joined from the reports' summaries, with Holm over the whole study, and the tables generated
  from it.

:mod:`train.report` re-exports the public names of the first four.
"""
