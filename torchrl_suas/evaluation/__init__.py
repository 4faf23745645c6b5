"""The evaluation protocol: which attacks a sweep runs (:mod:`torchrl_suas.evaluation.suite`)."""

from torchrl_suas.evaluation.suite import SUITES, AttackSpec, parse_suite

__all__ = ["SUITES", "AttackSpec", "parse_suite"]
