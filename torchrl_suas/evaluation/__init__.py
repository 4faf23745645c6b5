"""The evaluation protocol and its sweep.

- :mod:`.suite`: which attacks a sweep runs (``name@target`` entries, ``attacks=strongest``);
- :mod:`.config`: :class:`~.config.EvalConfig` (the schema of ``torchrl-suas evaluate``) and the
  protocol's constants (``PAPER_GRID``, ``SUITE_GRID``, the ``episodes.csv`` columns, ...);
- :mod:`.rollout`: one seeded rollout of a (possibly attacked) airspace under a policy;
- :mod:`.sweep`: the batched rollouts of a sweep, in worker processes, and its outputs
  (:func:`~.sweep.run_evaluation`: what ``torchrl-suas evaluate`` does);
- :mod:`.resume`: ``resume=<run folder>``, a killed sweep continued from its finished rollouts;
- :mod:`.selection`: the safest checkpoint of a training run on validation traffic
  (``tools/select_checkpoint.py`` runs its sweep).
"""

from torchrl_suas.evaluation.suite import SUITES, AttackSpec, parse_suite

__all__ = ["SUITES", "AttackSpec", "parse_suite"]
