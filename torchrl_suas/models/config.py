"""Architecture hyperparameters of the shared actor-critic (paper Fig. 2, Section III-B)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, Mapping

from torchrl_suas.models.normalization import ObservationScales

__all__ = ["SUASActorCriticConfig"]


def _check_int(name: str, value: Any, minimum: int) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
        raise ValueError(f"SUASActorCriticConfig.{name} must be an int >= {minimum}, got {value!r}")


@dataclass(frozen=True)
class SUASActorCriticConfig:
    """Hyperparameters of the Fig. 2 network; the number of intruders and actions come from specs.

    The default ``hidden=64, heads=4`` (42,884 parameters for m=5) costs about 0.14 s per forward+
    backward of 10^4 aircraft on one CPU thread (``hidden=128``: 167,684 parameters, about 0.4 s),
    so the 2e6-transition, 8-epoch PPO budget of Section IV-A fits in minutes on two CPU cores.

    Attributes:
        hidden: width of every embedding and hidden layer.
        heads: attention heads; must divide ``hidden``.
        encoder_layers: FC + LeakyReLU layers in the ownship and in the (shared) intruder encoder.
        head_layers: hidden FC + LeakyReLU layers in each of the policy and value heads.
        negative_slope: LeakyReLU negative slope.
        policy_init_scale: the last policy layer's initial weights are multiplied by this, so the
            initial policy is close to uniform (common PPO practice).
        shared_encoder: the paper's design (Section III-B): actor and critic share one encoder.
            ``False`` gives the critic an encoder of its own (same architecture), so the value loss
            no longer shapes the policy's features (*ours*, a training-dynamics factor).
        scales: fixed input normalisation (:class:`ObservationScales`).
    """

    hidden: int = 64
    heads: int = 4
    encoder_layers: int = 2
    head_layers: int = 1
    negative_slope: float = 0.01
    policy_init_scale: float = 0.01
    shared_encoder: bool = True
    scales: ObservationScales = field(default_factory=ObservationScales)

    def __post_init__(self) -> None:
        _check_int("hidden", self.hidden, 1)
        _check_int("heads", self.heads, 1)
        _check_int("encoder_layers", self.encoder_layers, 1)
        _check_int("head_layers", self.head_layers, 0)
        if self.hidden % self.heads:
            raise ValueError(
                f"SUASActorCriticConfig.heads ({self.heads}) must divide hidden ({self.hidden})"
            )
        for name in ("negative_slope", "policy_init_scale"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0:
                raise ValueError(f"SUASActorCriticConfig.{name} must be a number >= 0, got {value!r}")
        if not isinstance(self.shared_encoder, bool):
            raise ValueError(f"SUASActorCriticConfig.shared_encoder must be a bool, got {self.shared_encoder!r}")
        if not isinstance(self.scales, ObservationScales):
            raise ValueError(
                f"SUASActorCriticConfig.scales must be an ObservationScales, got {type(self.scales).__name__}"
            )

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (ints, floats), e.g. for checkpoint metadata."""
        out: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self)}
        out["scales"] = self.scales.to_dict()
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "SUASActorCriticConfig":
        """Inverse of :meth:`to_dict`; unknown keys raise ``ValueError`` naming them."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"SUASActorCriticConfig: unknown field(s) {unknown}")
        kwargs = dict(data)
        if "scales" in kwargs and isinstance(kwargs["scales"], Mapping):
            scale_names = {f.name for f in fields(ObservationScales)}
            bad = sorted(set(kwargs["scales"]) - scale_names)
            if bad:
                raise ValueError(f"SUASActorCriticConfig.scales: unknown field(s) {bad}")
            kwargs["scales"] = ObservationScales(**kwargs["scales"])
        return cls(**kwargs)
