"""torchrl-suas: robust MARL for small-UAS separation assurance under GPS spoofing, on TorchRL.

Subpackages follow the paper (Zongo et al., "Robust Multi-Agent Reinforcement Learning for Small
UAS Separation Assurance under GPS Degradation and Spoofing"):

- :mod:`torchrl_suas.envs`: the airspace of Section II / IV-A as a batched TorchRL ``EnvBase``;
- :mod:`torchrl_suas.transforms`: R-contamination GPS corruption (Definition 1, Theorem 1);
- :mod:`torchrl_suas.models`: the shared attention actor-critic of Fig. 2;
- :mod:`torchrl_suas.losses`: ``RobustClipPPOLoss`` (eq. full_actor_loss / total_loss);
- :mod:`torchrl_suas.recipes`: training and evaluation scripts.
"""

__version__ = "0.1.0"
