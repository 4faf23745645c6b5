"""The corruption bound kappa of ``eq:uncertainty_set`` and its validation.

``Omega(S) = {Xi : |Xi - S| <= kappa}`` (``eq:uncertainty_set``) is an entrywise box, so kappa has
one non-negative entry per observation entry, in the observation's physical units. A kappa of lower
rank broadcasts over the leading event dims (e.g. one value per feature, shared by every row).

AirspaceEnv default (:func:`airspace_kappa`), per feature of a row ``[x, y, psi, v, d_g, u_-]``,
the same for the ownship row and the ``m`` intruder rows:

======  =================  ===============================================================
entry   default            rationale
======  =================  ===============================================================
x, y    60 m               Section IV-A: urban GNSS position error ``kappa_x = kappa_y``
psi     5 deg (in rad)     Section IV-A: ``kappa_psi``; the observation is in radians
v       2 m/s              Section IV-A: ``kappa_v``
d_g     60 m (settable)    derived from GPS position: a 60 m position error moves the
                           along-route distance by at most 60 m (1-Lipschitz in position)
u_-     0                  the previous action is the agent's own command, not GPS-derived
======  =================  ===============================================================

On intruder rows the entries are *relative* positions ``x_j - x_o``; the paper's box is on the
entries of the observation matrix itself, so kappa applies entrywise there too.
"""

from __future__ import annotations

import math
from typing import Sequence

import torch

__all__ = [
    "KAPPA_XY",
    "KAPPA_PSI_DEG",
    "KAPPA_V",
    "KAPPA_DG",
    "AIRSPACE_POSITION_IDX",
    "airspace_kappa",
    "as_kappa",
    "check_kappa_event",
]

#: Section IV-A: position bound (m), each of x and y.
KAPPA_XY = 60.0
#: Section IV-A: heading bound (degrees; the observation is in radians).
KAPPA_PSI_DEG = 5.0
#: Section IV-A: speed bound (m/s).
KAPPA_V = 2.0
#: Along-route distance bound (m), ours: equal to the position bound (see the module docstring).
KAPPA_DG = 60.0
#: Features of an airspace row that are positions (x, y).
AIRSPACE_POSITION_IDX = (0, 1)


def airspace_kappa(
    kappa_dg: float = KAPPA_DG,
    *,
    kappa_xy: float = KAPPA_XY,
    kappa_psi_deg: float = KAPPA_PSI_DEG,
    kappa_v: float = KAPPA_V,
    kappa_u: float = 0.0,
    dtype: torch.dtype = torch.float32,
) -> torch.Tensor:
    """Per-feature kappa ``[x, y, psi, v, d_g, u_-]`` for ``AirspaceEnv`` (shape ``[6]``).

    ``airspace_kappa()`` is ``[60, 60, deg2rad(5), 2, 60, 0]``; it broadcasts over the ``1+m``
    rows of the observation ``[*B, N, 1+m, 6]``.
    """
    values = [kappa_xy, kappa_xy, math.radians(kappa_psi_deg), kappa_v, kappa_dg, kappa_u]
    return as_kappa(values, dtype=dtype)


def as_kappa(kappa: float | Sequence[float] | torch.Tensor, dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """kappa as a finite, non-negative tensor; raises ``ValueError`` otherwise."""
    try:
        k = torch.as_tensor(kappa, dtype=dtype).detach().clone()
    except (TypeError, ValueError, RuntimeError) as err:
        raise ValueError(f"kappa: expected a number, a sequence or a tensor, got {kappa!r} ({err})") from None
    if k.numel() == 0:
        raise ValueError("kappa: must not be empty")
    if not torch.isfinite(k).all():
        raise ValueError(f"kappa: must be finite, got {k.tolist()}")
    if (k < 0).any():
        raise ValueError(f"kappa: the bound of eq:uncertainty_set must be >= 0 entrywise, got {k.tolist()}")
    return k


def check_kappa_event(kappa: torch.Tensor, event_shape: Sequence[int]) -> None:
    """Raise ``ValueError`` unless ``kappa`` broadcasts to ``event_shape`` (one agent's observation).

    kappa may not carry batch or agent dims: it must have at most ``len(event_shape)`` dims.
    """
    event_shape = torch.Size(event_shape)
    ok = kappa.ndim <= len(event_shape)
    if ok:
        try:
            ok = torch.broadcast_shapes(kappa.shape, event_shape) == event_shape
        except RuntimeError:
            ok = False
    if not ok:
        raise ValueError(
            f"kappa: shape {list(kappa.shape)} does not broadcast to the observation's event shape "
            f"{list(event_shape)} (one agent's observation). airspace_kappa() is AirspaceEnv's "
            "per-feature [x, y, psi, v, d_g, u_-] vector; pass a kappa that fits other observations."
        )
