"""ActiveAgentsPolicy: same actions as the full-batch policy on active aircraft, hold elsewhere."""

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from torchrl_suas.envs import AirspaceEnv, NoControlPolicy
from torchrl_suas.models import make_actor_critic
from torchrl_suas.models.compact import ActiveAgentsPolicy


def test_compact_policy_matches_full_policy():
    env = AirspaceEnv(batch_size=[3], seed=0)
    td = env.rollout(250, NoControlPolicy(), break_when_any_done=False)[:, -1]["next"].exclude(("agents", "reward"))
    torch.manual_seed(0)
    ac = make_actor_critic(env, policy_init_scale=1.0)
    mask = td["agents", "mask"]
    assert 0 < mask.sum() < mask.numel()
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        full = ac.policy(td.clone())
        compact = ActiveAgentsPolicy(ac.policy)(td.clone())
    assert torch.equal(compact["agents", "action"][mask], full["agents", "action"][mask])
    assert (compact["agents", "action"][~mask] == 1).all()
    torch.testing.assert_close(compact["agents", "logits"][mask], full["agents", "logits"][mask])
