"""The report of a comparison, as a person reads it: the leaderboard
(:mod:`~training.comparison.report.leaderboard`), the verdicts against PCS
(:mod:`~training.comparison.report.verdicts`), ``results/report.md`` itself
(:mod:`~training.comparison.report.document`) and its figures (:mod:`~training.comparison.report.plots`)."""
