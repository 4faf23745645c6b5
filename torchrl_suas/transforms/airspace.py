""":func:`airspace_spoof_transform`: a ``GPSSpoofTransform`` with ``AirspaceEnv``'s defaults.

:class:`~torchrl_suas.transforms.GPSSpoofTransform` is generic: ``kappa`` is required and it reads no
masks unless told. On ``AirspaceEnv`` the bound is :func:`~torchrl_suas.transforms.airspace_kappa`
and padded aircraft slots / absent intruder rows are masked by
:data:`~torchrl_suas.transforms.AGENT_MASK_KEY` / :data:`~torchrl_suas.transforms.INTRUDER_MASK_KEY`;
this factory supplies those.
"""

from __future__ import annotations

from torch import nn

from torchrl_suas.transforms.gps_spoof import GPSSpoofTransform
from torchrl_suas.transforms.kappa import KAPPA_DG, airspace_kappa
from torchrl_suas.transforms.keys import AGENT_MASK_KEY, INTRUDER_MASK_KEY

__all__ = ["airspace_spoof_transform"]


def airspace_spoof_transform(critic: nn.Module | None = None, *, kappa_dg: float = KAPPA_DG,
                             **kwargs) -> GPSSpoofTransform:
    """:class:`~torchrl_suas.transforms.GPSSpoofTransform` for ``AirspaceEnv`` observations.

    Supplies ``kappa=airspace_kappa(kappa_dg=kappa_dg)`` (``[60 m, 60 m, 5 deg, 2 m/s, kappa_dg, 0]``
    per feature ``[x, y, psi, v, d_g, u_-]``), ``agent_mask_key=AGENT_MASK_KEY`` and
    ``entry_mask_key=INTRUDER_MASK_KEY``; every other keyword goes to the transform unchanged.

    Args:
        critic: the frozen teacher critic (the transform's ``teacher``), or None for attacks that
            need none.
        kappa_dg: the along-route distance bound (m) of :func:`~torchrl_suas.transforms.airspace_kappa`.
        **kwargs: :class:`~torchrl_suas.transforms.GPSSpoofTransform` keywords. A ``kappa=`` given here
            replaces ``airspace_kappa(kappa_dg=...)`` (``kappa_dg`` must then keep its default); a given
            ``agent_mask_key=`` / ``entry_mask_key=`` (None included) replaces the airspace's key.

    Examples:
        >>> from torchrl.envs import TransformedEnv
        >>> from torchrl_suas.envs import AirspaceEnv
        >>> from torchrl_suas.models import make_actor_critic
        >>> base = AirspaceEnv(batch_size=[4], seed=0)
        >>> critic = make_actor_critic(base).critic  # stands for a trained teacher's V(S)
        >>> env = TransformedEnv(base, airspace_spoof_transform(critic, corruption_prob=0.25, seed=0))
        >>> airspace_spoof_transform(critic, kappa_dg=30.0, attack="pgd", seed=0)
        GPSSpoofTransform(attack='pgd', corruption_prob=0, kappa=[60.0, 60.0, 0.0873, 2.0, 30.0, 0.0], ...)
    """
    if kwargs.get("kappa") is None:
        kwargs["kappa"] = airspace_kappa(kappa_dg=kappa_dg)
    elif kappa_dg != KAPPA_DG:
        raise ValueError("airspace_spoof_transform: pass either kappa= or kappa_dg=, not both")
    kwargs.setdefault("agent_mask_key", AGENT_MASK_KEY)
    kwargs.setdefault("entry_mask_key", INTRUDER_MASK_KEY)
    return GPSSpoofTransform(critic, **kwargs)
