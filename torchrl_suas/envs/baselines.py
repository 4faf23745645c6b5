"""Baseline controllers, usable anywhere a TorchRL policy is (rollouts, collectors, evaluation)."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from torchrl_suas.envs.airspace import HOLD_ACTION
from torchrl_suas.envs.keys import ACTION_KEY, MASK_KEY


class NoControlPolicy(TensorDictModuleBase):
    """Every aircraft holds its speed (action index 1, u = 0): the paper's unresolved traffic."""

    def __init__(self, mask_key=MASK_KEY, action_key=ACTION_KEY):
        super().__init__()
        self.in_keys = [mask_key]
        self.out_keys = [action_key]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        mask = tensordict.get(self.in_keys[0])
        tensordict.set(self.out_keys[0], torch.full(mask.shape, HOLD_ACTION, dtype=torch.long, device=mask.device))
        return tensordict


class RandomPolicy(TensorDictModuleBase):
    """Uniform random speed changes, from its own seeded generator (reproducible)."""

    def __init__(self, seed: int = 0, n_actions: int = 3, mask_key=MASK_KEY, action_key=ACTION_KEY):
        super().__init__()
        self.in_keys = [mask_key]
        self.out_keys = [action_key]
        self.n_actions = n_actions
        self._seed = seed
        self._generator: torch.Generator | None = None

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        mask = tensordict.get(self.in_keys[0])
        if self._generator is None or self._generator.device != mask.device:
            self._generator = torch.Generator(device=mask.device)
            self._generator.manual_seed(self._seed)
        action = torch.randint(self.n_actions, mask.shape, generator=self._generator, device=mask.device)
        tensordict.set(self.out_keys[0], action)
        return tensordict
