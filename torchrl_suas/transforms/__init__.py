"""R-contamination GPS corruption (Definition 1, Theorem 1) as TorchRL transforms.

- :class:`GPSSpoofTransform` (:mod:`.gps_spoof`): the transform of ``eq:r_contam`` (generic: ``kappa``
  required, no masks by default);
- :func:`airspace_spoof_transform` (:mod:`.airspace`): the transform with ``AirspaceEnv``'s kappa and masks;
- :mod:`.attacks`: pluggable attacks (``first_order``, ``pgd``, ``policy_kl``, ``uniform``,
  ``gaussian``, ``random_sign``, ``drag_off``, ``shared_source``, ``pa_ad``), :data:`ATTACKS`, :func:`make_attack`;
- :class:`VictimTransform` (:mod:`.victim`): the learned adversary's MDP, a fixed victim flying the
  airspace on R-contaminated observations towards the adversary's target actions;
- :mod:`.kappa`: the bound kappa of ``eq:uncertainty_set`` (:func:`airspace_kappa`);
- :mod:`.keys`: the keys the transform writes (import them in losses).
"""

from torchrl_suas.transforms.airspace import airspace_spoof_transform
from torchrl_suas.transforms.attacks import (
    ATTACKS,
    Attack,
    AttackContext,
    DirectorAttack,
    DragOffAttack,
    FirstOrderAttack,
    GaussianAttack,
    MixedAttack,
    PGDAttack,
    PolicyKLAttack,
    RandomSignAttack,
    SharedSourceAttack,
    TargetedPolicyAttack,
    UniformAttack,
    first_order_xi,
    make_attack,
    project,
    register_attack,
)
from torchrl_suas.transforms.gps_spoof import GPSSpoofTransform
from torchrl_suas.transforms.victim import VICTIM_MODES, VictimTransform
from torchrl_suas.transforms.kappa import (
    AIRSPACE_POSITION_IDX,
    KAPPA_DG,
    KAPPA_PSI_DEG,
    KAPPA_V,
    KAPPA_XY,
    airspace_kappa,
)
from torchrl_suas.transforms.keys import (
    ADV_OBS_KEY,
    AGENT_MASK_KEY,
    CLEAN_OBS_KEY,
    CORRUPTED_KEY,
    INTRUDER_MASK_KEY,
    OBS_KEY,
    derived_keys,
)

__all__ = [
    "GPSSpoofTransform",
    "airspace_spoof_transform",
    "ATTACKS",
    "Attack",
    "AttackContext",
    "DirectorAttack",
    "DragOffAttack",
    "FirstOrderAttack",
    "GaussianAttack",
    "MixedAttack",
    "PGDAttack",
    "PolicyKLAttack",
    "RandomSignAttack",
    "SharedSourceAttack",
    "TargetedPolicyAttack",
    "UniformAttack",
    "VICTIM_MODES",
    "VictimTransform",
    "first_order_xi",
    "make_attack",
    "project",
    "register_attack",
    "AIRSPACE_POSITION_IDX",
    "KAPPA_DG",
    "KAPPA_PSI_DEG",
    "KAPPA_V",
    "KAPPA_XY",
    "airspace_kappa",
    "ADV_OBS_KEY",
    "AGENT_MASK_KEY",
    "CLEAN_OBS_KEY",
    "CORRUPTED_KEY",
    "INTRUDER_MASK_KEY",
    "OBS_KEY",
    "derived_keys",
]
