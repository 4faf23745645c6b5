"""Run a per-agent policy on the active aircraft only (padded slots are about half of all slots)."""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase

from torchrl_suas.envs.airspace import HOLD_ACTION
from torchrl_suas.envs.keys import ACTION_KEY, MASK_KEY


class ActiveAgentsPolicy(TensorDictModuleBase):
    """Wrap ``policy`` so it only sees the rows where ``mask_key`` is True.

    The active rows of every input key are gathered into a flat batch ``[M]``, ``policy`` runs on
    it, and its outputs are scattered back to ``[*B, N, ...]``: the action of an inactive slot is
    ``hold`` (index 1), any other output is zero there. The result equals ``policy`` on the full batch
    for active aircraft (the policy acts per aircraft), at a fraction of the cost.
    """

    def __init__(self, policy: TensorDictModuleBase, mask_key=MASK_KEY, action_key=ACTION_KEY):
        super().__init__()
        self.policy = policy
        self.mask_key = mask_key
        self.in_keys = list(dict.fromkeys([*policy.in_keys, mask_key]))
        self.out_keys = list(policy.out_keys)
        self.action_key = action_key

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        mask = tensordict.get(self.mask_key)
        flat = TensorDict({k: tensordict.get(k)[mask] for k in self.policy.in_keys}, batch_size=[int(mask.sum())])
        out = self.policy(flat)
        for key in self.out_keys:
            value = out.get(key, None)
            if value is None:
                continue
            fill = HOLD_ACTION if key == self.action_key else 0
            full = torch.full((*mask.shape, *value.shape[1:]), fill, dtype=value.dtype, device=value.device)
            full[mask] = value
            tensordict.set(key, full)
        return tensordict
