"""Export of the trained actor for inference outside TorchRL: ONNX (onnxruntime) and ``torch.export``.

The exported graph is the pure-tensor path of the policy, :class:`ActorLogits`:
``policy_head(encoder(observation, intruder_mask))`` with

- ``observation`` float32 ``[n, 1+m, 6]``: per aircraft, row 0 the ownship ``[x, y, psi, v, d_g, u_-]``
  (m, m, rad, m/s, m, m/s) and rows ``1..m`` the intruders ``[dx, dy, psi, v, d_g, u_-]`` (dx, dy
  relative to the ownship), the ``("agents", "observation")`` rows of :class:`~torchrl_suas.envs.AirspaceEnv`;
- ``intruder_mask`` bool ``[n, 1+m]``: True for real rows (row 0 is ignored; padded intruder rows may
  hold anything, even NaN);
- output ``logits`` float32 ``[n, 3]``; the greedy action is ``argmax``: 0 is -2.57 m/s, 1 hold,
  2 +2.57 m/s (:data:`SPEED_COMMANDS`, the default ``speed_delta``).

``n`` (aircraft per call) is a dynamic dimension. The normalisation of
:mod:`~torchrl_suas.models.normalization` is inside the graph: feed physical units.

The ONNX path needs the optional ``[export]`` extra (``onnx``, ``onnxscript``, ``onnxruntime``), imported
only by the functions that use it. Files are written atomically: a temporary file beside ``out``,
checked (``check_onnx`` / ``check_pt2`` against the TorchRL policy) before it replaces ``out``, see
:func:`export_actor`.
"""

from __future__ import annotations

import importlib.util
import logging
import os
import tempfile
import warnings
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import torch
from tensordict import TensorDict
from torch import nn
from torchrl.envs.utils import ExplorationType, set_exploration_type

from torchrl_suas.envs.keys import ACTION_KEY, INTRUDER_MASK_KEY, LOGITS_KEY, OBSERVATION_KEY
from torchrl_suas.models.actor_critic import SUASActorCritic

__all__ = ["FORMATS", "INPUT_NAMES", "OUTPUT_NAME", "ONNX_OPSET", "SPEED_COMMANDS", "EXPORT_PACKAGES",
           "ActorLogits", "ExportCheck", "missing_packages", "actor_parameters",
           "export_onnx", "export_pt2", "check_onnx", "check_pt2", "export_actor"]

FORMATS = ("onnx", "pt2")
INPUT_NAMES = ("observation", "intruder_mask")
OUTPUT_NAME = "logits"
ONNX_OPSET = 18
#: Speed command (m/s) of action indices 0, 1, 2 with the paper's ``speed_delta`` of 2.57 m/s.
SPEED_COMMANDS = (-2.57, 0.0, 2.57)
#: The modules of the ``[export]`` extra that the ONNX path needs.
EXPORT_PACKAGES = ("onnx", "onnxscript", "onnxruntime")


class ActorLogits(nn.Module):
    """``(observation [n, 1+m, 6], intruder_mask [n, 1+m]) -> logits [n, 3]``: the actor of ``model``
    (its shared encoder and policy head, the same parameter objects) without TensorDict or distribution."""

    def __init__(self, model: SUASActorCritic) -> None:
        super().__init__()
        self.encoder = model.encoder
        self.head = model.policy_head

    def forward(self, observation: torch.Tensor, intruder_mask: torch.Tensor) -> torch.Tensor:
        return self.head(self.encoder(observation, intruder_mask))


@dataclass(frozen=True)
class ExportCheck:
    """An exported file against the TorchRL policy on the same rows, at each batch size in ``sizes``."""

    sizes: tuple[int, ...]
    max_abs_diff: float  # over every logit of every size
    action_mismatches: int  # rows whose argmax differs from the policy's greedy action
    atol: float

    @property
    def actions_equal(self) -> bool:
        return self.action_mismatches == 0

    @property
    def ok(self) -> bool:
        return self.max_abs_diff <= self.atol and self.actions_equal

    def to_dict(self) -> dict:
        return {**asdict(self), "sizes": list(self.sizes), "actions_equal": self.actions_equal, "ok": self.ok}

    def summary(self, what: str) -> str:
        verdict = "ok" if self.ok else "FAILED"
        return (f"check {verdict}: {what} vs the torch policy at n = {', '.join(map(str, self.sizes))}: max |logit diff| "
                f"{self.max_abs_diff:.2e} (atol {self.atol:g}), {self.action_mismatches} greedy action(s) differ")


def missing_packages(fmt: str) -> list[str]:
    """The packages of the ``[export]`` extra that format ``fmt`` needs and this environment lacks."""
    return [p for p in EXPORT_PACKAGES if importlib.util.find_spec(p) is None] if fmt == "onnx" else []


def actor_parameters(model: SUASActorCritic) -> int:
    """Parameters of the exported actor (shared encoder + policy head; the value head is not exported)."""
    return sum(p.numel() for p in ActorLogits(model).parameters())


def _dynamic_shapes() -> dict:
    n = torch.export.Dim("n", min=1)
    return {INPUT_NAMES[0]: {0: n}, INPUT_NAMES[1]: {0: n}}


def _example(observation: torch.Tensor, intruder_mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    # at least 2 rows, so that the exporter does not specialise n to 0 or 1
    observation, intruder_mask = observation.float().cpu(), intruder_mask.bool().cpu()
    if observation.shape[0] < 2:
        observation, intruder_mask = observation.expand(2, -1, -1), intruder_mask.expand(2, -1)
    return observation.contiguous(), intruder_mask.contiguous()


@contextmanager
def _quiet_exporter():
    """Silence the exporter's warnings about optional torchvision ops and deprecations."""
    logger = logging.getLogger("torch.onnx")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        logger.setLevel(level)


def export_onnx(model: SUASActorCritic, path: str | os.PathLike, observation: torch.Tensor,
                intruder_mask: torch.Tensor, metadata: dict[str, str] | None = None) -> Path:
    """Write the actor of ``model`` as one ONNX file (opset :data:`ONNX_OPSET`, weights inside) at ``path``,
    traced on the example rows ``observation`` / ``intruder_mask`` with a dynamic ``n``; ``metadata``
    goes into the model's ``metadata_props``, the exporter's per-node debug records (source paths and
    stack traces) are dropped. Not atomic by itself (:func:`export_actor` is)."""
    module = ActorLogits(model).eval()
    with torch.no_grad(), _quiet_exporter():
        program = torch.onnx.export(module, _example(observation, intruder_mask), dynamo=True,
                                    dynamic_shapes=_dynamic_shapes(), input_names=list(INPUT_NAMES),
                                    output_names=[OUTPUT_NAME], opset_version=ONNX_OPSET, verbose=False)
        for node in program.model.graph.all_nodes():  # debug info: stack traces with this machine's paths
            node.metadata_props.clear()
        program.model.metadata_props.update({str(k): str(v) for k, v in (metadata or {}).items()})
        program.save(str(path), external_data=False)
    return Path(path)


def export_pt2(model: SUASActorCritic, path: str | os.PathLike, observation: torch.Tensor,
               intruder_mask: torch.Tensor) -> Path:
    """Write the actor of ``model`` as a ``torch.export`` program (``torch.export.load(path).module()``)
    at ``path``, with a dynamic ``n``. Not atomic by itself (:func:`export_actor` is)."""
    module = ActorLogits(model).eval()
    with torch.no_grad(), _quiet_exporter():
        program = torch.export.export(module, _example(observation, intruder_mask), dynamic_shapes=_dynamic_shapes())
    torch.export.save(program, str(path))
    return Path(path)


def _torch_reference(model: SUASActorCritic, observation, intruder_mask):
    """Logits and greedy actions of the TorchRL policy itself (ProbabilisticActor, deterministic mode)."""
    td = TensorDict({OBSERVATION_KEY: observation, INTRUDER_MASK_KEY: intruder_mask}, batch_size=[observation.shape[0]])
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        out = model.policy(td)
    return out.get(LOGITS_KEY).cpu().numpy(), out.get(ACTION_KEY).cpu().numpy()


def _compare(run: Callable[[np.ndarray, np.ndarray], np.ndarray], model, observation, intruder_mask,
             sizes, atol: float) -> ExportCheck:
    observation, intruder_mask = observation.float().cpu(), intruder_mask.bool().cpu()
    n = observation.shape[0]
    sizes = tuple(dict.fromkeys(min(int(s), n) for s in (sizes or (n, 1))))
    worst, mismatches = 0.0, 0
    for size in sizes:
        obs, mask = observation[:size], intruder_mask[:size]
        ref_logits, ref_actions = _torch_reference(model, obs, mask)
        logits = np.asarray(run(obs.numpy(), mask.numpy()))
        if logits.shape != ref_logits.shape:
            raise ValueError(f"exported actor returned logits of shape {logits.shape}, expected {ref_logits.shape}")
        worst = max(worst, float(np.abs(logits - ref_logits).max()))
        mismatches += int((logits.argmax(-1) != ref_actions).sum())
    return ExportCheck(sizes=sizes, max_abs_diff=worst, action_mismatches=mismatches, atol=float(atol))


def check_onnx(path: str | os.PathLike, model: SUASActorCritic, observation: torch.Tensor,
               intruder_mask: torch.Tensor, atol: float = 1e-5, sizes=None) -> ExportCheck:
    """onnxruntime on ONNX file ``path`` against the TorchRL policy of ``model`` (its logits and greedy
    actions) on the rows ``observation`` / ``intruder_mask``, run at each batch size of ``sizes``
    (default: all rows, then one row: two values of the dynamic ``n``); also runs ``onnx.checker``."""
    import onnx
    import onnxruntime as ort

    onnx.checker.check_model(str(path))
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])

    def run(obs, mask):
        return session.run([OUTPUT_NAME], {INPUT_NAMES[0]: obs, INPUT_NAMES[1]: mask})[0]

    return _compare(run, model, observation, intruder_mask, sizes, atol)


def check_pt2(path: str | os.PathLike, model: SUASActorCritic, observation: torch.Tensor,
              intruder_mask: torch.Tensor, atol: float = 1e-5, sizes=None) -> ExportCheck:
    """The ``torch.export`` program at ``path``, loaded back, against the TorchRL policy (as :func:`check_onnx`)."""
    module = torch.export.load(str(path)).module()

    def run(obs, mask):
        with torch.no_grad():
            return module(torch.from_numpy(obs), torch.from_numpy(mask)).numpy()

    return _compare(run, model, observation, intruder_mask, sizes, atol)


def export_actor(model: SUASActorCritic, out: str | os.PathLike, fmt: str, observation: torch.Tensor,
                 intruder_mask: torch.Tensor, *, check: bool = True, atol: float = 1e-5,
                 metadata: dict[str, str] | None = None) -> ExportCheck | None:
    """Export the actor of ``model`` in format ``fmt`` (``onnx`` or ``pt2``) to ``out``, atomically.

    The file is written to a temporary name beside ``out``; with ``check``, it is checked on the rows
    ``observation`` / ``intruder_mask`` (:func:`check_onnx` / :func:`check_pt2`) and a failed check raises
    ``RuntimeError`` leaving ``out`` untouched; then it replaces ``out``. Returns the check (or None).
    """
    if fmt not in FORMATS:
        raise ValueError(f"fmt must be one of {FORMATS}, got {fmt!r}")
    out = Path(out)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.stem}.", suffix=f".tmp{out.suffix}")
    os.close(fd)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # the mode of a plain new file, not mkstemp's 0600
        if fmt == "onnx":
            export_onnx(model, tmp, observation, intruder_mask, metadata=metadata)
        else:
            export_pt2(model, tmp, observation, intruder_mask)
        result = None
        if check:
            result = (check_onnx if fmt == "onnx" else check_pt2)(tmp, model, observation, intruder_mask, atol=atol)
            if not result.ok:
                raise RuntimeError(f"{out}: not written, the exported actor does not match the policy: "
                                   + result.summary(fmt))
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return result
