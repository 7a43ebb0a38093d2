"""Imitation, the parts of ``python -m training.imitate``: the teachers by name
(:mod:`~training.imitation.teachers`) and the fit of the student (:mod:`~training.imitation.fit`)."""
