"""The comparison: the benchmark suite, running every policy on it, the statistics' tables, reports and
figures. ``python -m training.comparison`` runs it (:mod:`training.comparison.compare`); it may import
the learning side of :mod:`training` (to load agents), never the other way round.
"""
