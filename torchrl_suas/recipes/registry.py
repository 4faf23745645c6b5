"""Name -> recipe (schema + entry point). Recipes are imported lazily, so the CLI starts fast."""

from __future__ import annotations

import importlib
from dataclasses import dataclass


@dataclass(frozen=True)
class Recipe:
    module: str
    schema_name: str
    summary: str

    def load(self):
        mod = importlib.import_module(self.module)
        return getattr(mod, self.schema_name), mod.run

    @property
    def schema(self):
        return self.load()[0]


RECIPES = {
    "evaluate": Recipe("torchrl_suas.recipes.evaluate", "EvalConfig",
                       "safety metrics of policies over a grid of corruption rates R (Fig. 3)"),
    "train": Recipe("torchrl_suas.recipes.train", "TrainConfig",
                    "phase 1: PPO training of the nominal teacher (R = 0)"),
    "robust": Recipe("torchrl_suas.recipes.robust", "RobustConfig",
                     "phase 2: robust PPO under R-contamination with the KL terms (Algorithm 1)"),
    "adversary": Recipe("torchrl_suas.recipes.adversary", "AdversaryConfig",
                        "a learned adversary (PA-AD director) of a trained policy, for pa_ad@adversary"),
    "ablate": Recipe("torchrl_suas.recipes.ablate", "AblateConfig",
                     "Fig. 5: train and evaluate the invariance/anchor ablation variants"),
    "reproduce": Recipe("torchrl_suas.recipes.reproduce", "ReproduceConfig",
                        "the paper end to end: phase 1, phase 2, ablations, sweeps, figures, report"),
    "export": Recipe("torchrl_suas.recipes.export", "ExportConfig",
                     "the actor as ONNX (onnxruntime-checked) or torch.export, for onboard inference"),
    "export-scenario": Recipe("torchrl_suas.recipes.export_scenario", "ExportScenarioConfig",
                              "one episode's traffic and routes as a BlueSky .scn scenario file"),
}
