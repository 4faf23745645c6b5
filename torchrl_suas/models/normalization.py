"""Fixed, stationary input normalisation of the local traffic state (paper Section II-A, IV-A).

The observation of one ownship is the matrix :math:`\\bm S_t \\in \\mathbb R^{(1+m)\\times 6}` of
Section II-A, in physical units: row 0 is the ownship ``[x, y, psi, v, d_g, u_-]`` and rows
``1..m`` are intruders ``[x_j - x_o, y_j - y_o, psi_j, v_j, d_g_j, u_-_j]``.

The map from physical units to network inputs is a fixed affine map per feature, plus
``(sin psi, cos psi)`` for the heading. It uses no running statistics, so the input-to-output map
of the actor-critic only changes through its trained parameters, and it is differentiable
everywhere: the first-order GPS adversary of eq. (nominal_teacher_adv_state) differentiates the
critic with respect to the *physical* observation, through this map.

Scales (defaults of :class:`ObservationScales`), each chosen so the feature is O(1) over the
scenario of Section IV-A:

=====================  =============================  =====================================
feature                transform                      rationale
=====================  =============================  =====================================
ownship x, y           ``x / 10 km``                  local airspace spans ~[0, 10] km
intruder dx, dy        ``dx / 500 m``                 detection radius d_r = 500 m
heading psi            ``(sin psi, cos psi)``         continuous across the 2 pi wrap
speed v                ``(v - 20 m/s) / 10 m/s``      cruise 20 m/s, range [7.5, 36] m/s
distance to goal d_g   ``d_g / 10 km``                route lengths ~ airspace size
previous action u_-    ``u_- / 2.57 m/s``             u_- in {-dv, 0, +dv}, dv = 2.57 m/s
=====================  =============================  =====================================
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import torch

__all__ = [
    "N_RAW_FEATURES",
    "N_NORMALIZED_FEATURES",
    "ObservationScales",
    "normalize_rows",
]

#: Features per aircraft row of the physical observation ``[x, y, psi, v, d_g, u_-]``.
N_RAW_FEATURES = 6
#: Features per row after normalisation (heading becomes sin and cos).
N_NORMALIZED_FEATURES = 7


@dataclass(frozen=True)
class ObservationScales:
    """Physical scales of the fixed input normalisation (see the module docstring).

    Attributes:
        position: ownship x, y scale in metres (local airspace size).
        relative_position: intruder dx, dy scale in metres (detection radius d_r, Section IV-A).
        speed_center: speed subtracted before scaling, m/s (MK30 cruise speed, Section IV-A).
        speed: speed scale, m/s.
        distance_to_goal: d_g scale in metres.
        action: previous-action scale, m/s (the speed step dv = 2.57 m/s, Section II-A).
    """

    position: float = 10_000.0
    relative_position: float = 500.0
    speed_center: float = 20.0
    speed: float = 10.0
    distance_to_goal: float = 10_000.0
    action: float = 2.57

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ValueError(f"ObservationScales.{f.name} must be a number, got {value!r}")
            if f.name != "speed_center" and not value > 0:
                raise ValueError(f"ObservationScales.{f.name} must be > 0, got {value!r}")

    def to_dict(self) -> dict[str, float]:
        """Plain-float dict (checkpoint metadata)."""
        return {k: float(v) for k, v in asdict(self).items()}


def normalize_rows(rows: torch.Tensor, position_scale: float, scales: ObservationScales) -> torch.Tensor:
    """Map physical aircraft rows ``[..., 6]`` to network inputs ``[..., 7]``.

    Args:
        rows: ``[x, y, psi, v, d_g, u_-]`` in m, rad, m/s, m, m/s (for intruders, x and y are
            relative to the ownship).
        position_scale: scale for the first two columns (``scales.position`` for the ownship,
            ``scales.relative_position`` for intruders).
        scales: the other fixed scales.

    Returns:
        ``[x/s, y/s, sin psi, cos psi, (v - v_c)/s_v, d_g/s_d, u_-/s_u]``; out of place, so it is
        differentiable with respect to ``rows``.
    """
    if rows.shape[-1] != N_RAW_FEATURES:
        raise ValueError(f"expected {N_RAW_FEATURES} features per row, got shape {tuple(rows.shape)}")
    xy, psi, v, d_g, u_prev = rows.split([2, 1, 1, 1, 1], dim=-1)
    return torch.cat(
        [
            xy / position_scale,
            torch.sin(psi),
            torch.cos(psi),
            (v - scales.speed_center) / scales.speed,
            d_g / scales.distance_to_goal,
            u_prev / scales.action,
        ],
        dim=-1,
    )
