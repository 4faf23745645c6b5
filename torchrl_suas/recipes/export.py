"""``torchrl-suas export policy=<name|checkpoint> format=onnx out=<file>``: the actor for onboard inference.

Writes one file, no run folder: the actor of a trained policy (a shipped name, a checkpoint file or a
run folder), ``(observation [n, 1+m, 6] float32, intruder_mask [n, 1+m] bool) -> logits [n, 3]`` with
a dynamic ``n`` (:mod:`torchrl_suas.models.export`):

- ``format=onnx`` (needs the ``[export]`` extra): one ONNX file, weights inside, checked with
  onnxruntime; ``format=pt2``: a ``torch.export`` program (``torch.export.load(out).module()``).
- ``check=true`` (default): before it replaces ``out``, the written file runs on the active aircraft
  of the shipped ``reference_batch.pt`` (all rows, then one row) against the TorchRL policy: logits
  within ``atol`` (1e-5) and identical greedy actions, else nothing is written.
- ``out`` must end in ``.onnx`` / ``.pt2``; an existing ``out`` is refused unless ``overwrite=true``.
  The file is written atomically (a temporary file beside it, then a rename); a missing parent folder
  is made.
- ``env.*``: the airspace the policy was trained for, if not the paper's (e.g. ``env.max_intruders``).

Every bad value is a config error naming its key before anything is written. Prints the file's size,
the actor's parameter count and the check; returns them as a dict.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from torchrl_suas.models.export import FORMATS, INPUT_NAMES, OUTPUT_NAME, actor_parameters, export_actor, missing_packages
from torchrl_suas.pretrained import reference_rows
from torchrl_suas.runs.config import ConfigError, check, check_loadable, checkpoint_path, scenario

__all__ = ["ExportConfig", "run"]


@dataclass
class ExportConfig:
    policy: str = "robust"  # shipped policy name, checkpoint file or run folder
    format: str = "onnx"  # onnx | pt2
    out: str = ""  # the file to write, e.g. robust.onnx
    overwrite: bool = False  # replace an existing out
    check: bool = True  # check the written file against the torch policy before it replaces out
    atol: float = 1e-5  # largest |logit difference| the check accepts
    env: dict = field(default_factory=dict)  # ScenarioConfig overrides: the airspace the policy acts in

    def __post_init__(self):
        check(self.format in FORMATS, "format", f"one of {', '.join(FORMATS)}", self.format)
        missing = missing_packages(self.format)
        if missing:
            raise ConfigError(f"format: {self.format} needs the [export] extra ({', '.join(missing)} not installed): "
                              "pip install -c constraints.txt -e '.[export]'")
        check(bool(self.out), "out", f"the file to write, e.g. out=robust.{self.format}", self.out)
        out = Path(self.out)
        check(out.suffix == f".{self.format}", "out", f"a file name ending in .{self.format} (format={self.format})",
              self.out)
        check(not out.exists() or (self.overwrite and out.is_file()), "out",
              "a file that does not exist yet (overwrite=true replaces an existing file)", self.out)
        check(self.atol > 0, "atol", "> 0", self.atol)
        check_loadable(checkpoint_path(self.policy, "policy"), self.scenario(), "policy")

    def scenario(self):
        return scenario(self)


def run(cfg: ExportConfig) -> dict:
    """Export the actor of ``cfg.policy`` to ``cfg.out``; returns ``out``, ``format``, ``bytes``,
    ``parameters``, ``rows`` (aircraft rows checked) and ``check`` (:class:`ExportCheck` as a dict, or None)."""
    airspace = cfg.scenario()
    source = checkpoint_path(cfg.policy, "policy")
    model = check_loadable(source, airspace, "policy")
    observation, intruder_mask = reference_rows(airspace)
    rows, delta = 1 + airspace.max_intruders, airspace.speed_delta
    metadata = {
        "torchrl_suas.policy": cfg.policy,
        "torchrl_suas.inputs": f"{INPUT_NAMES[0]} float32 [n, {rows}, 6] physical units: ownship row "
                               "[x m, y m, psi rad, v m/s, d_g m, u_prev m/s], then intruder rows with x, y relative; "
                               f"{INPUT_NAMES[1]} bool [n, {rows}] (True: real row)",
        "torchrl_suas.output": f"{OUTPUT_NAME} float32 [n, 3]; argmax 0, 1, 2 = speed command "
                               f"{-delta:g}, 0, {delta:g} m/s",
    }
    out = Path(cfg.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    result = export_actor(model, out, cfg.format, observation, intruder_mask, check=cfg.check, atol=cfg.atol,
                          metadata=metadata if cfg.format == "onnx" else None)
    size, parameters = out.stat().st_size, actor_parameters(model)
    print(f"exported the actor of {cfg.policy} ({source}) to {out}: {cfg.format}, {size / 1024:.1f} KiB, "
          f"{parameters:,} parameters; {INPUT_NAMES[0]} [n, {rows}, 6] + {INPUT_NAMES[1]} [n, {rows}] -> "
          f"{OUTPUT_NAME} [n, 3]")
    what = "onnxruntime" if cfg.format == "onnx" else "torch.export program"
    if result is not None:
        print(result.summary(f"{what} on {observation.shape[0]} reference aircraft rows"))
    return {"out": str(out), "format": cfg.format, "bytes": size, "parameters": parameters,
            "rows": int(observation.shape[0]), "check": result.to_dict() if result is not None else None}
