"""The set policies' networks (:mod:`~training.networks.set_networks`) and their SB3 policies and
heads (:mod:`~training.networks.set_policy`), for the ``observation="set"`` environments."""
