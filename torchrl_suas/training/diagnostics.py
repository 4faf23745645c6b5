"""Training-dynamics diagnostics: how decisive the policy is and which loss term moves which part.

Two measurements, logged every iteration by :func:`torchrl_suas.training.loop.train`:

- :func:`policy_statistics`, on the collector batch (the behaviour policy's own logits): the median
  gap between the two largest logits, over all active aircraft and over those observing at least
  one intruder (where a decision matters), and the share of each action under greedy
  (``argmax``) and sampled selection. A near-uniform policy has gaps near 0 and greedy shares that
  can differ arbitrarily from the sampled ones.
- :func:`term_gradient_norms`, on one minibatch: the gradient norm of each ``loss_*`` term
  separately, restricted to each parameter group of the actor-critic (the shared encoder, the
  policy head, the value head; :meth:`~torchrl_suas.models.SUASActorCritic.parameter_groups`).
  The PPO update clips the norm of the *sum* (``max_grad_norm``); these norms show which term
  dominates it, e.g. the entropy bonus against the clipped surrogate ``loss_objective``.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import torch
from tensordict import TensorDictBase

from torchrl_suas.envs.keys import ACTION_KEY, INTRUDER_MASK_KEY, LOGITS_KEY, MASK_KEY

__all__ = ["ACTION_NAMES", "policy_statistics", "term_gradient_norms"]

#: The airspace's actions (``AirspaceEnv``: 0 is -2.57 m/s, 1 hold, 2 +2.57 m/s).
ACTION_NAMES = ("decelerate", "hold", "accelerate")



@torch.no_grad()
def policy_statistics(data: TensorDictBase, logits_key=LOGITS_KEY, action_key=ACTION_KEY, mask_key=MASK_KEY,
                      intruder_mask_key=INTRUDER_MASK_KEY, action_names: Sequence[str] = ACTION_NAMES) -> dict:
    """Decisiveness of the behaviour policy on a collector batch ``[B, T]`` (agents ``[B, T, N]``).

    Returns ``policy/logit_gap_median`` (median over active aircraft of the largest minus the second
    largest logit), ``policy/logit_gap_median_intruders`` (same, aircraft with >= 1 intruder in
    view; absent if none), and for each action ``policy/greedy_share/<name>`` (share of active
    aircraft whose argmax is that action) and ``policy/sampled_share/<name>`` (share of the actions
    actually taken).

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> data = TensorDict({"agents": TensorDict({
        ...     "logits": torch.tensor([[[[0.0, 1.0, 0.5], [2.0, 0.0, 0.0]]]]),
        ...     "action": torch.tensor([[[1, 2]]]),
        ...     "mask": torch.tensor([[[True, True]]]),
        ...     "intruder_mask": torch.tensor([[[[True, True], [True, False]]]]),
        ... }, batch_size=[1, 1, 2])}, batch_size=[1, 1])
        >>> out = policy_statistics(data)
        >>> out["policy/logit_gap_median_intruders"], out["policy/greedy_share/hold"]
        (0.5, 0.5)
    """
    agents = data.get(logits_key[:-1]) if len(logits_key) > 1 else data
    mask = data.get(mask_key)
    logits = data.get(logits_key)[mask]
    out: dict[str, float] = {}
    if logits.shape[0] == 0:
        return out
    top2 = logits.topk(2, dim=-1).values
    gap = top2[..., 0] - top2[..., 1]
    # torch.median returns the lower of the two middle values; the statistic is the usual median
    out["policy/logit_gap_median"] = float(gap.quantile(0.5))
    if intruder_mask_key[-1] in agents.keys():
        seen = data.get(intruder_mask_key)[mask][..., 1:].any(-1)
        if seen.any():
            out["policy/logit_gap_median_intruders"] = float(gap[seen].quantile(0.5))
    n_actions = logits.shape[-1]
    greedy = torch.bincount(logits.argmax(-1), minlength=n_actions).double() / logits.shape[0]
    taken = data.get(action_key)[mask].reshape(-1)
    sampled = torch.bincount(taken, minlength=n_actions).double() / max(taken.numel(), 1)
    names = list(action_names) if len(action_names) == n_actions else [str(i) for i in range(n_actions)]
    for i, name in enumerate(names):
        out[f"policy/greedy_share/{name}"] = float(greedy[i])
        out[f"policy/sampled_share/{name}"] = float(sampled[i])
    return out


def term_gradient_norms(terms: Mapping[str, torch.Tensor], groups: Mapping[str, Sequence[torch.nn.Parameter]]
                        ) -> dict:
    """L2 norm of ``d term / d params`` for every (loss term, parameter group): ``grad/<term>/<group>``.

    ``terms`` is a loss output (its ``loss_*`` entries that require grad are used; the graph is kept,
    so the caller can still backpropagate their sum). A group a term does not reach has norm 0.

    Examples:
        >>> import torch
        >>> w, b = torch.nn.Parameter(torch.tensor([3.0, 4.0])), torch.nn.Parameter(torch.tensor(1.0))
        >>> out = term_gradient_norms({"loss_a": (w * torch.tensor([1.0, 2.0])).sum(), "loss_b": 2 * b},
        ...                           {"w": [w], "b": [b]})
        >>> {k: round(v, 4) for k, v in out.items()}
        {'grad/loss_a/w': 2.2361, 'grad/loss_a/b': 0.0, 'grad/loss_b/w': 0.0, 'grad/loss_b/b': 2.0}
    """
    names = list(groups)
    flat = [p for name in names for p in groups[name]]
    sizes = [len(groups[name]) for name in names]
    out: dict[str, float] = {}
    for key, value in terms.items():
        if not key.startswith("loss_") or not isinstance(value, torch.Tensor) or not value.requires_grad:
            continue
        grads = torch.autograd.grad(value.sum(), flat, retain_graph=True, allow_unused=True)
        start = 0
        for name, size in zip(names, sizes):
            squares = [g.pow(2).sum() for g in grads[start:start + size] if g is not None]
            out[f"grad/{key}/{name}"] = float(torch.stack(squares).sum().sqrt()) if squares else 0.0
            start += size
    return out
