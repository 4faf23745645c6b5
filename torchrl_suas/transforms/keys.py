"""Tensordict keys written and read by :class:`~torchrl_suas.transforms.GPSSpoofTransform`.

The defaults follow the ``AirspaceEnv`` layout (multi-agent group ``"agents"``). For another
observation key ``k`` the transform derives its output keys from ``k`` the same way
(:func:`derived_keys`): ``("agents", "observation")`` gives the three ``("agents", ...)`` keys
below, and a root ``"observation"`` (e.g. a ``GymEnv``) gives ``"observation_clean"``,
``"observation_adv"`` and ``"corrupted"``.

After the transform, the observation key holds what the agent *observes* (``tilde S`` of
``eq:obs_kernel``): the adversarial observation where the agent is corrupted, the true one elsewhere.
"""

from __future__ import annotations

from tensordict.utils import NestedKey

from torchrl_suas.envs.keys import ADV_OBS_KEY, CLEAN_OBS_KEY, CORRUPTED_KEY, INTRUDER_MASK_KEY, MASK_KEY, OBS_KEY

__all__ = [
    "OBS_KEY",
    "CLEAN_OBS_KEY",
    "ADV_OBS_KEY",
    "CORRUPTED_KEY",
    "AGENT_MASK_KEY",
    "INTRUDER_MASK_KEY",
    "CLEAN_SUFFIX",
    "ADV_SUFFIX",
    "CORRUPTED_NAME",
    "derived_keys",
]

# The defaults are the airspace's keys (:mod:`torchrl_suas.envs.keys`):
# - ``OBS_KEY``: the observation (true ``S_{t+1}`` before the transform, observed ``tilde S_{t+1}`` after it);
# - ``CLEAN_OBS_KEY``: the true (clean) observation ``S_{t+1}``, float ``[*B, N, *event]``;
# - ``ADV_OBS_KEY``: the adversarial observation ``Xi_{t+1}`` (``eq:nominal_teacher_adv_state`` by default),
#   computed for *every* agent, corrupted or not, so the robust value loss can use it;
# - ``CORRUPTED_KEY``: per-agent corruption flag, bool ``[*B, N, 1]`` (same layout as the per-agent
#   ``done``); True where the observation key holds ``Xi`` (the ``R`` branch of ``eq:r_contam``);
# - ``AGENT_MASK_KEY``: active-aircraft mask ``[*B, N]``; padded slots (False) are never perturbed;
# - ``INTRUDER_MASK_KEY``: real-row mask ``[*B, N, 1+m]``; absent intruder rows are never perturbed.
AGENT_MASK_KEY: NestedKey = MASK_KEY

CLEAN_SUFFIX = "_clean"
ADV_SUFFIX = "_adv"
CORRUPTED_NAME = "corrupted"


def _as_tuple(key: NestedKey) -> tuple[str, ...]:
    if isinstance(key, str):
        return (key,)
    if isinstance(key, tuple) and key and all(isinstance(k, str) for k in key):
        return key
    raise ValueError(f"expected a str or a non-empty tuple of str as a key, got {key!r}")


def _unwrap(key: tuple[str, ...]) -> NestedKey:
    return key[0] if len(key) == 1 else key


def derived_keys(observation_key: NestedKey) -> tuple[NestedKey, NestedKey, NestedKey]:
    """``(clean, adv, corrupted)`` keys for ``observation_key``, in the observation's group.

    >>> derived_keys(("agents", "observation"))
    (('agents', 'observation_clean'), ('agents', 'observation_adv'), ('agents', 'corrupted'))
    >>> derived_keys("observation")
    ('observation_clean', 'observation_adv', 'corrupted')
    """
    key = _as_tuple(observation_key)
    group, leaf = key[:-1], key[-1]
    return (
        _unwrap(group + (leaf + CLEAN_SUFFIX,)),
        _unwrap(group + (leaf + ADV_SUFFIX,)),
        _unwrap(group + (CORRUPTED_NAME,)),
    )


def group_of(key: NestedKey) -> tuple[str, ...]:
    """The group (parent) of a key: ``()`` for a root key."""
    return _as_tuple(key)[:-1]
