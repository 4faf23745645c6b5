"""The experiments of ``reproduce`` and ``ablate``: presets, the schema, and the stages of one training seed.

Per training seed, each stage in its own folder under the run folder, skipped when its outputs exist
and match its config hash (:mod:`torchrl_suas.runs.stages`):

1. ``seed<k>/nominal``: phase 1, the nominal teacher;
2. ``seed<k>/robust``: phase 2, Algorithm 1 (teacher = stage 1);
3. ``seed<k>/<variant>``: the ablations ``inv_only``, ``anchor_only``, ``neither`` (``full`` is
   stage 2, not trained again), in ``workers`` processes;
4. ``seed<k>/select_<name>`` (with ``selection.enabled``): checkpoint selection on validation traffic
   of every phase-2 policy trained here (:func:`select_stages`); the sweep evaluates the chosen
   checkpoints;
5. ``seed<k>/eval``: the evaluation sweep of the policies over the R grid (``suite=paper``: the
   first-order adversary of the nominal teacher's critic, greedy; ``suite=strongest``: the suite).

With ``backend=ray`` (:mod:`torchrl_suas.experiments.ray_stages`) every training stage of every seed
is a Ray task and every rollout chunk of the sweeps another; the stages, folders and records are the
same.
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Optional

from torchrl_suas.envs import ScenarioConfig
from torchrl_suas.evaluation.config import SUITE_EPISODES, SUITE_GRID
from torchrl_suas.evaluation.suite import SUITES, parse_suite
from torchrl_suas.experiments.pipeline import PHASES, POLICIES, VARIANTS, evaluation_stage, selection_stage, training_stage
from torchrl_suas.pretrained import available, shipped_path
from torchrl_suas.runs.compose import load_presets
from torchrl_suas.runs.config import ConfigError, RayConfig, RecipeConfig, check, check_backend, scenario_of, to_dict

__all__ = ["PRESETS", "POLICIES", "SUITE_PROTOCOLS", "ReproduceConfig", "stage_plan", "run_seed", "run_seeds",
           "preset_policies", "shipped_seeds", "shipped_policies", "log", "train_common", "phase2_common", "phase2_jobs",
           "evaluation_args", "SELECTION_DEFAULTS", "select_stages"]

#: The presets (``conf/preset/<name>.yaml``): ``quick`` (a smoke run), ``paper`` (the paper's
#: budgets and grid), ``tuned`` (ours: c_H = 0.01, see docs/training-dynamics.md), ``tuned_x4_d005``
#: (ours: ``tuned`` with phase 2 at 4x the budget and the delay term), ``tuned_warm_d005_sel``
#: (ours: ``tuned`` with phase 2 warm-started, the delay term and checkpoint selection) and
#: ``tuned_warm_d005_x2_sel`` (ours: ``tuned_warm_d005_sel`` with phase 2 at 2x the budget), see
#: docs/report-tuned.md.
PRESETS = load_presets()
#: Defaults of the optional preset keys: the ablation variants trained besides ``robust``, the
#: suffix of the preset's shipped policy names (``robust`` + ``_tuned`` + ``_seed<k>`` for k > 0; or a
#: mapping policy -> suffix) and the overrides of its phase-2 stages only (on top of ``train``).
PRESET_DEFAULTS = {"variants": ["inv_only", "anchor_only", "neither"], "shipped": "", "robust_train": {}}
#: The evaluation protocols of ``suite=``: evaluate overrides of the sweep stage.
SUITE_PROTOCOLS = {
    "paper": {"attack": "first_order", "attack_target": "teacher"},
    "strongest": {"attacks": "strongest", "action_modes": ["greedy", "sampled"]},
}
#: Training seed k's sweep is seeded ``EVAL_SEED_BASE + EVAL_SEED_STRIDE * k``: seed 0 keeps
#: ``evaluate``'s default ``eval_seed``, and each training seed is evaluated on other traffic (a
#: rollout's seed is ``eval_seed`` plus its offset in the sweep, a multiple of ``max_batch``).
EVAL_SEED_BASE = 20_000
EVAL_SEED_STRIDE = 1000
#: Checkpoint selection on validation traffic (:mod:`torchrl_suas.evaluation.selection`), the keys of
#: ``selection`` and the preset's ``selection`` and their defaults: off unless ``enabled``; training
#: seed k's validation sweep is seeded ``eval_seed + EVAL_SEED_STRIDE * k`` (traffic the test sweeps
#: never meet, which ``ReproduceConfig`` checks), ``episodes`` per R over ``corruption_probs``, under
#: ``attacks``, greedy and sampled; ``max_delay``: the rule's efficiency bound (seconds per completed
#: flight at the smallest R). The defaults are the rule of docs/report-tuned.md, "Checkpoint selection
#: on validation traffic".
SELECTION_DEFAULTS = {"enabled": False, "eval_seed": 70_000, "episodes": 16, "corruption_probs": [0.0, 0.95],
                      "attacks": ["first_order@teacher", "first_order@policy_critic"], "max_delay": 60.0}
#: Agent-transitions per PPO iteration at ``num_envs * rollout_steps`` = 1600 airspace steps (the
#: shipped runs: 735,624 in 30 iterations), for the number of checkpoints in the ETA only.
AGENT_TRANSITIONS_PER_1600_FRAMES = 24_500
#: Seconds per unit of work on the 2-core reference machine (README, Performance), for the ETA only:
#: per agent-transition of phase 1 / phase 2, per simulated second of an evaluation episode, and
#: ``suite_<name>``, the evaluation's cost relative to the paper's protocol (``bench/suite_cost.py``).
#: Measured at 17ab462 alone: ``reproduce preset=paper 'seeds=[1]' workers=2`` (nominal 168 s, each
#: phase-2 stage 322-333 s two at a time, sweep 687 s) and the strongest suite's 576-702 s per
#: paper-preset seed.
COST_PER_UNIT = {"train": 1 / 12000, "robust": 1 / 6000, "episode_s": 0.065 / 1000, "suite_paper": 1.0,
                 "suite_strongest": 25.0}


@dataclass
class ReproduceConfig(RecipeConfig):
    """Schema of ``reproduce``. Empty / zero fields take the preset's value.

    preset: quick | paper | tuned | tuned_x4_d005 | tuned_warm_d005_sel | tuned_warm_d005_x2_sel. seeds: training seeds. total_agent_transitions: budget per training.
    episodes, corruption_probs: the evaluation sweep. train: extra overrides of every training stage
    (e.g. ``train.num_envs=32``); robust_train: overrides of the phase-2 stages only (robust and its
    variants), on top of ``train`` and ``train_env``, ``env`` merged key by key (e.g.
    ``robust_train.total_agent_transitions=8000000 robust_train.env.lambda_delay=0.005``: the 4x robust
    stage with the delay term of docs/report-tuned.md); train_env: scenario overrides for training only (evaluation always
    uses ``env`` on top of the preset's evaluation scenario: the paper scenario for ``paper``, a 300 s
    horizon for ``quick``). variants: ablations to train besides ``full`` (default: the preset's;
    ``tuned`` trains ``neither`` only). workers: processes for the phase-2 trainings and the sweep.
    pretrained: do not train (stages 1-3); sweep the preset's shipped policies instead (``quick``:
    the paper's; any shipped training seeds; ``seeds`` defaults to [0]),
    then write the figures and report. suite: the evaluation protocol: ``paper`` (the first-order
    attack from the nominal teacher's critic, greedy actions) or ``strongest`` (``attacks=strongest``,
    greedy and sampled actions, on ``SUITE_GRID`` with ``SUITE_EPISODES`` episodes per R unless
    ``corruption_probs`` / ``episodes`` are given; the paper's protocol is its first entry).
    backend: ``local`` (this process and ``workers`` processes) or ``ray``: every training stage and
    every evaluation rollout chunk a Ray task (``ray.address``, ``ray.num_cpus_per_task``,
    ``ray.max_retries``; ``workers`` is then unused: Ray runs as many tasks as the CPUs allow).
    selection: checkpoint selection of the phase-2 policies trained here, on top of the preset's
    (keys and defaults: ``SELECTION_DEFAULTS``), e.g. ``selection.enabled=true``; each candidate is a
    periodic checkpoint of the run (``robust_train.checkpoint_every`` sets how many there are).
    """

    preset: str = "quick"
    seeds: list = field(default_factory=list)
    total_agent_transitions: int = 0
    episodes: int = 0
    corruption_probs: list = field(default_factory=list)
    train: dict = field(default_factory=dict)
    robust_train: dict = field(default_factory=dict)
    train_env: dict = field(default_factory=dict)
    variants: Optional[list] = None
    workers: int = 1
    pretrained: bool = False
    suite: str = "paper"
    backend: str = "local"
    ray: RayConfig = field(default_factory=RayConfig)
    selection: dict = field(default_factory=dict)

    def __post_init__(self):
        super().__post_init__()
        check_backend(self.backend)
        check(self.preset in PRESETS, "preset", f"one of {sorted(PRESETS)}", self.preset)
        check(all(v in VARIANTS and v != "full" for v in self.resolved("variants")), "variants",
              f"a subset of {[v for v in VARIANTS if v != 'full']}", self.variants)
        check(self.total_agent_transitions >= 0, "total_agent_transitions", ">= 0 (0: the preset's)",
              self.total_agent_transitions)
        check(self.episodes >= 0, "episodes", ">= 0 (0: the preset's)", self.episodes)
        check(self.workers >= 1, "workers", ">= 1", self.workers)
        check(self.suite in SUITE_PROTOCOLS, "suite", f"one of {sorted(SUITE_PROTOCOLS)}", self.suite)
        self._check_robust_train()
        self._check_selection()
        if self.pretrained and not self.seeds:
            self.seeds = [0]
        if self.pretrained:
            trained = preset_policies(self.preset)[2:]
            check(set(self.resolved("variants")) <= set(trained), "variants",
                  f"a subset of the preset's shipped variants {list(trained)} with pretrained=true", self.variants)
            shipped = shipped_seeds(self.preset)
            check(set(int(s) for s in self.resolved("seeds")) <= set(shipped), "seeds",
                  f"shipped training seeds {shipped} with pretrained=true", self.seeds)

    def _check_robust_train(self) -> None:
        """``robust_train``: fields of the robust recipe; its ``env``, valid scenario fields."""
        extra = self.robust_train
        check(isinstance(extra.get("env", {}), dict), "robust_train.env", "a mapping of scenario fields", extra.get("env"))
        known = {f.name for f in fields(PHASES["robust"][0])}
        unknown = sorted(set(extra) - known)
        check(not unknown, f"robust_train.{unknown[0] if unknown else ''}", "a field of the robust recipe", extra)
        scenario_of(extra.get("env", {}), key="robust_train.env")

    def resolved_selection(self) -> dict:
        """``SELECTION_DEFAULTS`` with the preset's ``selection`` and this config's on top."""
        return {**SELECTION_DEFAULTS, **PRESETS[self.preset].get("selection", {}), **self.selection}

    def _check_selection(self) -> None:
        """``selection``: known keys, valid values, and validation traffic disjoint from every test sweep's."""
        unknown = sorted(set(self.selection) - set(SELECTION_DEFAULTS))
        check(not unknown, f"selection.{unknown[0] if unknown else ''}", f"one of {sorted(SELECTION_DEFAULTS)}",
              self.selection)
        sel = self.resolved_selection()
        check(isinstance(sel["enabled"], bool), "selection.enabled", "true or false", sel["enabled"])
        if not sel["enabled"]:
            return
        check(isinstance(sel["episodes"], int) and sel["episodes"] >= 1, "selection.episodes", "an integer >= 1",
              sel["episodes"])
        check(isinstance(sel["eval_seed"], int) and sel["eval_seed"] >= 0, "selection.eval_seed", "an integer >= 0",
              sel["eval_seed"])
        probs = sel["corruption_probs"]
        check(isinstance(probs, list) and probs and all(isinstance(r, (int, float)) and 0 <= r <= 1 for r in probs),
              "selection.corruption_probs", "a non-empty list of probabilities in [0, 1]", probs)
        check(isinstance(sel["max_delay"], (int, float)) and sel["max_delay"] > 0, "selection.max_delay",
              "a number of seconds > 0", sel["max_delay"])
        try:
            parse_suite(sel["attacks"])
        except (TypeError, ValueError) as err:
            check(False, "selection.attacks", f"a suite name or a list of name@target entries ({err})", sel["attacks"])
        seeds = [int(s) for s in self.resolved("seeds")]
        tests = [range(EVAL_SEED_BASE + EVAL_SEED_STRIDE * k, EVAL_SEED_BASE + EVAL_SEED_STRIDE * k
                       + len(self.resolved("corruption_probs")) * self.resolved("episodes")) for k in seeds]
        for k in seeds:
            start = sel["eval_seed"] + EVAL_SEED_STRIDE * k
            validation = range(start, start + len(probs) * sel["episodes"])
            for test in tests:
                if validation.start < test.stop and test.start < validation.stop:
                    raise ConfigError(f"selection.eval_seed: training seed {k}'s validation rollouts (seeds "
                                      f"{validation.start}-{validation.stop - 1}) meet a test sweep's ({test.start}-"
                                      f"{test.stop - 1}): pick traffic the test never meets, got {sel['eval_seed']}")

    def resolved(self, name: str):
        """A field's value, or the preset's when the field is empty / zero (the suite's grid for
        ``corruption_probs`` with ``suite=strongest``)."""
        value = getattr(self, name)
        if name == "variants":  # None: the preset's; [] trains no ablation variant
            return list(value if value is not None else PRESETS[self.preset].get(name, PRESET_DEFAULTS[name]))
        if not value and self.suite == "strongest" and name in ("corruption_probs", "episodes"):
            return list(SUITE_GRID) if name == "corruption_probs" else SUITE_EPISODES
        return value if value else PRESETS[self.preset][name]


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def stage_plan(cfg, seeds, given=(), policies: tuple[str, ...] = POLICIES) -> dict[str, float]:
    """Estimated seconds of every stage of :func:`run_seed` over ``seeds`` (the pipeline's ETA);
    ``given``: the policies that are not trained (existing checkpoints)."""
    budget, budget2 = cfg.resolved("total_agent_transitions"), phase2_common(cfg, 0)["total_agent_transitions"]
    horizon = {**PRESETS[cfg.preset]["eval_env"], **cfg.env}.get("horizon", ScenarioConfig.horizon)
    phase2 = [name for name in ("robust", *cfg.resolved("variants")) if name not in given]
    evaluated = [p for p in ("nominal", "robust", *cfg.resolved("variants")) if p in policies]
    plan, selecting = {}, _selection_cost(cfg, horizon) if cfg.resolved_selection()["enabled"] else 0.0
    for seed in seeds:
        if "nominal" not in given:
            plan[f"seed{seed}/nominal"] = budget * COST_PER_UNIT["train"]
        plan.update({f"seed{seed}/{name}": budget2 * COST_PER_UNIT["robust"] for name in phase2})
        if selecting:
            plan.update({f"seed{seed}/select_{name}": selecting for name in phase2})
        plan[f"seed{seed}/eval"] = (len(evaluated) * cfg.resolved("episodes") * len(cfg.resolved("corruption_probs"))
                                    * horizon * COST_PER_UNIT["episode_s"] * COST_PER_UNIT[f"suite_{cfg.suite}"])
    return plan


def _selection_cost(cfg, horizon: float) -> float:
    """Estimated seconds of one phase-2 policy's validation sweep: its checkpoints (from the budget and
    ``checkpoint_every``) x episodes x R x the attacks and action modes, at the strongest suite's rate."""
    sel, common = cfg.resolved_selection(), phase2_common(cfg, 0)
    defaults = {f.name: f.default for f in fields(PHASES["robust"][0])}
    frames = common.get("num_envs", defaults["num_envs"]) * common.get("rollout_steps", defaults["rollout_steps"])
    iterations = common["total_agent_transitions"] / (AGENT_TRANSITIONS_PER_1600_FRAMES * frames / 1600)
    every = common.get("checkpoint_every", defaults["checkpoint_every"]) or max(
        1, int(horizon // common.get("rollout_steps", defaults["rollout_steps"])))
    per_attack = COST_PER_UNIT["suite_strongest"] / len(SUITES["strongest"])  # greedy and sampled
    return ((int(iterations // every) + 1) * sel["episodes"] * len(sel["corruption_probs"]) * horizon
            * COST_PER_UNIT["episode_s"] * per_attack * len(parse_suite(sel["attacks"])))


def train_common(cfg, seed: int) -> dict:
    """The overrides every training stage of training seed ``seed`` shares."""
    preset = PRESETS[cfg.preset]
    return {"seed": seed, "total_agent_transitions": cfg.resolved("total_agent_transitions"),
            "device": cfg.device, "threads": cfg.threads, "progress": cfg.progress,
            "logger": {"backend": cfg.logger.backend},
            "env": {**cfg.env, **preset["train_env"], **cfg.train_env}, **preset["train"], **cfg.train}


def phase2_common(cfg, seed: int) -> dict:
    """The overrides the phase-2 stages of training seed ``seed`` share: :func:`train_common` with the
    preset's and the config's ``robust_train`` on top (``env`` merged key by key)."""
    common = train_common(cfg, seed)
    for extra in (PRESETS[cfg.preset].get("robust_train", PRESET_DEFAULTS["robust_train"]), cfg.robust_train):
        common = {**common, **extra, "env": {**common["env"], **extra.get("env", {})}}
    return common


def phase2_jobs(cfg, checkpoints: dict[str, str]) -> dict[str, dict]:
    """The robust trainings still to run (name -> robust overrides), teacher = ``checkpoints["nominal"]``."""
    return {name: {"teacher": checkpoints["nominal"], **VARIANTS["full" if name == "robust" else name]}
            for name in ["robust", *cfg.resolved("variants")] if name not in checkpoints}


def _sweep_common(cfg, eval_seed: int) -> dict:
    """The evaluate overrides every sweep of a reproduction shares (rollouts seeded from ``eval_seed``)."""
    common = {"device": cfg.device, "threads": cfg.threads, "progress": cfg.progress, "workers": cfg.workers,
              "env": {**PRESETS[cfg.preset]["eval_env"], **cfg.env}, "eval_seed": eval_seed}
    if cfg.backend == "ray":  # the sweep's rollout chunks as Ray tasks too (empty values: the defaults)
        common.update(backend="ray", ray={k: v for k, v in to_dict(cfg.ray).items() if v != ""})
    return common


def evaluation_args(cfg, seed: int, checkpoints: dict[str, str], policies: tuple[str, ...]) -> tuple:
    """The arguments of the sweep stage after ``name, folder``: (policies, teacher, sweep, common)."""
    sweep = {"episodes": cfg.resolved("episodes"), "corruption_probs": cfg.resolved("corruption_probs"),
             **SUITE_PROTOCOLS[cfg.suite]}
    evaluated = {k: v for k, v in checkpoints.items() if k in policies}
    return evaluated, checkpoints["nominal"], sweep, _sweep_common(cfg, EVAL_SEED_BASE + EVAL_SEED_STRIDE * seed)


def select_stages(cfg, root: Path, seed: int, names, checkpoints: dict[str, str], progress=None) -> list[dict]:
    """With ``selection.enabled``, checkpoint selection of the phase-2 policies ``names`` that this run
    trained (:func:`~torchrl_suas.experiments.pipeline.selection_stage`, in ``seed<k>/select_<name>``);
    ``checkpoints[name]`` becomes the chosen checkpoint. Returns the stage records (none when disabled)."""
    sel = cfg.resolved_selection()
    if not sel["enabled"]:
        return []
    sweep = {"episodes": sel["episodes"], "corruption_probs": sel["corruption_probs"], "attacks": sel["attacks"],
             "action_modes": ["greedy", "sampled"], "plot": False}
    common = _sweep_common(cfg, sel["eval_seed"] + EVAL_SEED_STRIDE * seed)
    folder, records = Path(root) / f"seed{seed}", []
    for name in names:
        records.append(selection_stage(f"seed{seed}/select_{name}", folder / f"select_{name}", folder / name,
                                       checkpoints["nominal"], sweep, common, sel["max_delay"], log=log,
                                       progress=progress))
        checkpoints[name] = records[-1]["result"]["checkpoint"]
    return records


def run_seeds(cfg, root: Path, seeds: list[int], given: dict[int, dict[str, str]],
              policies: tuple[str, ...] = POLICIES, progress=None) -> dict[int, tuple[list[dict], dict[str, str]]]:
    """:func:`run_seed` of every seed: one seed after another, or with ``backend=ray`` all at once
    (:func:`torchrl_suas.experiments.ray_stages.run_seeds_on_ray`)."""
    if cfg.backend == "ray":
        from torchrl_suas.experiments.ray_stages import run_seeds_on_ray  # imports Ray

        return run_seeds_on_ray(cfg, root, seeds, given, policies, progress)
    return {seed: run_seed(cfg, root, seed, given.get(seed), policies, progress) for seed in seeds}


def run_seed(cfg, root: Path, seed: int, given: dict[str, str] | None = None,
             policies: tuple[str, ...] = POLICIES, progress=None) -> tuple[list[dict], dict[str, str]]:
    """Stages 1-5 for one training seed; returns their records (the last is the evaluation) and
    the checkpoint of every policy (with selection: the chosen ones).

    ``given``: existing checkpoints (policy name -> file) used instead of training those policies
    (the ``ablate`` recipe's teacher and full run; every policy with ``pretrained=true``).
    ``policies``: which policies the sweep evaluates.
    """
    if cfg.backend == "ray":
        return run_seeds(cfg, root, [seed], {seed: dict(given or {})}, policies, progress)[seed]
    folder = root / f"seed{seed}"
    common = train_common(cfg, seed)
    checkpoints, records = dict(given or {}), []
    if "nominal" not in checkpoints:
        records.append(training_stage(f"seed{seed}/nominal", "train", folder / "nominal", {}, common, log=log,
                                      progress=progress))
        checkpoints["nominal"] = records[-1]["result"]["checkpoint"]
    jobs = phase2_jobs(cfg, checkpoints)
    for name, rec in _phase2_stages(cfg, folder, seed, jobs, phase2_common(cfg, seed), progress).items():
        records.append(rec)
        checkpoints[name] = rec["result"]["checkpoint"]
    records += select_stages(cfg, root, seed, list(jobs), checkpoints, progress)
    records.append(evaluation_stage(f"seed{seed}/eval", folder / "eval",
                                    *evaluation_args(cfg, seed, checkpoints, policies), log=log, progress=progress))
    return records, checkpoints


def _phase2_stages(cfg, folder: Path, seed: int, jobs: dict, common: dict, progress) -> dict[str, dict]:
    """The robust training stages (all depend on the teacher only): one after another, or in
    ``cfg.workers`` processes with one torch thread each (several single-thread trainings use the
    cores better than one multi-thread training). The stage records are the same either way."""
    if not jobs:
        return {}
    stage = {name: (f"seed{seed}/{name}", "robust", folder / name, settings) for name, settings in jobs.items()}
    if cfg.workers <= 1 or len(jobs) <= 1:
        return {name: training_stage(*args, common, log=log, progress=progress) for name, args in stage.items()}
    quiet = {**common, "threads": 1, "progress": False}
    start = time.strftime("%Y-%m-%d %H:%M:%S")
    if progress is not None:
        progress.started(" + ".join(args[0] for args in stage.values()))
    with ProcessPoolExecutor(cfg.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {name: pool.submit(training_stage, *args, quiet, log=log) for name, args in stage.items()}
        records = {}
        for name, future in futures.items():
            records[name] = future.result()
            if progress is not None:  # a record finished before this pipeline started was skipped
                ran = records[name]["finished"] >= start
                progress.finished(stage[name][0]) if ran else progress.skipped(stage[name][0])
    return records


def _shipped_name(policy: str, seed: int, preset: str = "paper") -> str:
    """``robust``, ``robust_seed1`` (paper preset); ``robust_tuned``, ``robust_tuned_seed1`` (tuned);
    ``nominal_tuned``, ``robust_x4_d005_tuned`` (tuned_x4_d005, whose ``shipped`` maps policy -> suffix)."""
    suffix = PRESETS[preset].get("shipped", PRESET_DEFAULTS["shipped"])
    base = policy + (suffix[policy] if isinstance(suffix, dict) else suffix)
    return base if seed == 0 else f"{base}_seed{seed}"


def preset_policies(preset: str) -> tuple[str, ...]:
    """The policies a preset trains: nominal, robust and its variants."""
    return ("nominal", "robust", *PRESETS[preset].get("variants", PRESET_DEFAULTS["variants"]))


def shipped_seeds(preset: str = "paper") -> list[int]:
    """Training seeds of which every policy of ``preset`` is shipped (``quick`` uses the paper's)."""
    names = set(available())
    nominal = _shipped_name("nominal", 0, preset)
    candidates = {0} | {int(n.rsplit("_seed", 1)[1]) for n in names if n.startswith(f"{nominal}_seed")}
    return sorted(k for k in candidates if all(_shipped_name(p, k, preset) in names for p in preset_policies(preset)))


def shipped_policies(cfg, seed: int = 0) -> dict[str, str]:
    """Policy name -> shipped checkpoint of the preset's policies for training ``seed``
    (``pretrained=true``: stages 1-3 are not run; the sweep, figures and report use these)."""
    return {name: str(shipped_path(_shipped_name(name, seed, cfg.preset)))
            for name in ("nominal", "robust", *cfg.resolved("variants"))}
