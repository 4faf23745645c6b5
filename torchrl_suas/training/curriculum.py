"""The corruption-rate curriculum of phase 2 (Algorithm 1, line 7: ``R ~ curriculum``).

``staged`` (default) walks the list in equal shares of the budget; ``sampled`` draws one value per
iteration from a generator seeded by ``(seed, iteration)``, so a resumed run draws the same values.
:class:`CurriculumHook` sets the transform's ``corruption_prob`` before each collection (with
``collector.backend=ray``, on every Ray actor's transform).
"""

from __future__ import annotations

import torch

from torchrl_suas.training.builders import episode_seed
from torchrl_suas.training.config import RobustConfig
from torchrl_suas.training.loop import TrainContext, TrainHook

__all__ = ["curriculum_value", "episode_spoof_seed", "CurriculumHook", "SpoofSeedHook", "CURRICULUM_STREAM",
           "SPOOF_SEED_OFFSET"]

#: ``episode_seed(seed, CURRICULUM_STREAM + iteration)`` seeds the sampled curriculum's draw: a
#: stream index (a prime) far above any episode index, so it never shares a seed with an episode.
CURRICULUM_STREAM = 1_000_003
#: The transform's corruption draws use ``episode_seed(seed + SPOOF_SEED_OFFSET, episode)``: a run
#: seed (a prime offset) that no other run of a sweep over seeds 0, 1, 2, ... uses for its env.
SPOOF_SEED_OFFSET = 7919


def curriculum_value(cfg: RobustConfig, agent_transitions: int, iteration: int) -> float:
    """R for the next iteration (Algorithm 1, line 7: ``R ~ curriculum``)."""
    values = [float(r) for r in cfg.curriculum]
    if cfg.curriculum_mode == "sampled":
        gen = torch.Generator().manual_seed(episode_seed(cfg.seed, CURRICULUM_STREAM + iteration))
        return values[int(torch.randint(len(values), (), generator=gen))]
    progress = min(agent_transitions / cfg.total_agent_transitions, 1.0 - 1e-12)
    return values[int(progress * len(values))]


def episode_spoof_seed(ctx: TrainContext) -> int | None:
    """The seed of the transform's corruption draws for the episode the loop has just started (None
    mid-episode): ``episode_seed(seed + SPOOF_SEED_OFFSET, episode)``."""
    if ctx.state.steps_into_episode != 0:
        return None
    return episode_seed(ctx.cfg.seed + SPOOF_SEED_OFFSET, ctx.state.episodes_started)


class SpoofSeedHook(TrainHook):
    """Reseeds the collector env's transform (``set_seed``) at every episode, as the curriculum does,
    for a run whose R is fixed (the ``adversary`` recipe)."""

    name = "spoof_seed"

    def on_iteration_start(self, ctx: TrainContext) -> None:
        seed = episode_spoof_seed(ctx)
        if seed is not None:
            ctx.env.transform.set_seed(seed)


class CurriculumHook(TrainHook):
    """Sets the transform's ``corruption_prob`` before each collection; reseeds it every episode."""

    name = "curriculum"

    def on_iteration_start(self, ctx: TrainContext) -> None:
        seed = episode_spoof_seed(ctx)
        prob = curriculum_value(ctx.cfg, ctx.state.agent_transitions, ctx.state.iteration)
        if ctx.env is None:  # collector.backend=ray: the transforms live in the Ray actors
            ctx.collector.set_spoof(prob, seed)
            self._remote_prob = prob
            return
        transform = ctx.env.transform
        if seed is not None:
            transform.set_seed(seed)
        transform.corruption_prob = prob

    def on_iteration_end(self, ctx: TrainContext, metrics: dict) -> None:
        prob = self._remote_prob if ctx.env is None else float(ctx.env.transform.corruption_prob.mean())
        metrics["train/corruption_prob"] = prob
