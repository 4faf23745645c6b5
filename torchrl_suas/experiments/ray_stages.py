"""``reproduce`` and ``ablate`` with ``backend=ray``: every training stage a Ray task, Ray ordering them.

The stages, folders and records are those of :func:`~torchrl_suas.experiments.reproduction.run_seed`
(``seed<k>/nominal``, ``seed<k>/<robust variant>``, ``seed<k>/eval``). This process, the driver:

1. checks every training stage whose inputs exist and skips it when it is up to date (the same
   check as ``backend=local``: :func:`~torchrl_suas.runs.stages.up_to_date`);
2. submits every other training stage of every seed as one Ray task
   (:func:`~torchrl_suas.runs.ray_backend.submit`): a seed's robust stages name its nominal task
   as a dependency, so Ray starts them once their teacher is trained, and everything else runs in
   parallel as far as the cluster's CPUs allow (critical path: one nominal, then one robust training);
3. writes each training stage's record (``stage.json``) when its task returns, and runs a seed's
   checkpoint selection (with ``selection.enabled``) and sweep
   (:func:`~torchrl_suas.experiments.pipeline.evaluation_stage`, whose rollout chunks are Ray tasks
   too) once all of that seed's trainings are recorded.

Files. A training task writes its checkpoints and logs into its stage folder under the run folder,
and the robust tasks read their teacher's checkpoint from there; a task whose worker process dies is
rerun by Ray (``ray.max_retries``) and resumes from its stage's latest checkpoint
(:func:`~torchrl_suas.experiments.pipeline.train_in_folder`). The evaluation tasks return their
rows as Ray objects and the driver writes the sweep's files. On a cluster the run folder must
therefore be on a filesystem that every node mounts at the same path.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from torchrl_suas.experiments.pipeline import (
    _checkpoint_matches,
    evaluation_stage,
    train_in_folder,
    training_overrides,
    training_record,
    training_spec,
)
from torchrl_suas.experiments.reproduction import (
    POLICIES,
    evaluation_args,
    log,
    phase2_common,
    phase2_jobs,
    select_stages,
    train_common,
)
from torchrl_suas.runs.config import parse_config
from torchrl_suas.runs.ray_backend import ray_session, submit, task_threads
from torchrl_suas.runs.stages import record_stage, up_to_date
from torchrl_suas.training.phases import PHASES

__all__ = ["TrainingTask", "run_seeds_on_ray", "submit_training"]


@dataclass
class TrainingTask:
    """One training stage of the Ray pipeline: its overrides, its task while it runs, its record."""

    seed: int
    name: str  # nominal, robust, inv_only, ...
    recipe: str  # train | robust
    folder: Path
    overrides: list[str]
    ref: object = None  # the Ray task's ObjectRef while it runs
    record: dict | None = field(default=None, repr=False)

    @property
    def label(self) -> str:
        return f"seed{self.seed}/{self.name}"

    @property
    def checkpoint(self) -> str:
        return str(self.folder / "checkpoints" / "final.pt")

    def config(self):
        return parse_config(PHASES[self.recipe][0], self.overrides)


def _check(task: TrainingTask, progress) -> dict | None:
    """The stage's record if it is up to date (then it is not run); needs its teacher's checkpoint."""
    cfg = task.config()
    record = up_to_date(task.label, task.folder, training_spec(task.recipe, cfg), log=log,
                        schema=PHASES[task.recipe][0],
                        verify=lambda rec: _checkpoint_matches(task.folder / "checkpoints" / "final.pt", cfg))
    if record is not None and progress is not None:
        progress.skipped(task.label)
    return training_record(record, task.folder) if record is not None else None


def submit_training(task: TrainingTask, ray_cfg, threads: int, after: tuple = ()):
    """Submit ``task``'s stage work (train or resume in its folder) as a Ray task; returns its ObjectRef."""
    task.ref = submit(train_in_folder, task.recipe, task.folder, task.overrides, log, ray_cfg=ray_cfg,
                      threads=threads, after=after)
    return task.ref


def _record(task: TrainingTask, out: dict) -> dict:
    """Write the record of a training task that has returned (the driver writes every record)."""
    record = record_stage(task.label, task.folder, training_spec(task.recipe, task.config()), out["result"],
                          out["wall_s"], log=log)
    return training_record(record, task.folder)


def run_seeds_on_ray(cfg, root: Path, seeds: list[int], given: dict[int, dict[str, str]],
                     policies: tuple[str, ...] = POLICIES, progress=None) -> dict[int, tuple[list[dict], dict]]:
    """:func:`~torchrl_suas.experiments.reproduction.run_seed` of every seed, as Ray tasks; returns
    seed -> (stage records, checkpoints) like the local backend."""
    import ray

    with ray_session(cfg.ray):
        root = Path(root).resolve()  # the tasks may run in another working directory (or on another node)
        threads = task_threads(cfg.threads, cfg.ray)
        tasks: dict[int, list[TrainingTask]] = {seed: [] for seed in seeds}
        checkpoints = {seed: dict(given.get(seed) or {}) for seed in seeds}

        def start(task: TrainingTask, after: tuple = ()) -> None:
            log(f"[{task.label}] submitted as a Ray task{' (it starts when its teacher is trained)' if after else ''}")
            if progress is not None:
                progress.started(task.label)
            submit_training(task, cfg.ray, threads, after)

        for seed in seeds:
            folder = root / f"seed{seed}"
            common = {**train_common(cfg, seed), "threads": threads, "progress": False}
            common2 = {**phase2_common(cfg, seed), "threads": threads, "progress": False}
            teacher_task: tuple = ()
            if "nominal" not in checkpoints[seed]:
                task = TrainingTask(seed, "nominal", "train", folder / "nominal",
                                    training_overrides(folder / "nominal", {}, common))
                tasks[seed].append(task)
                task.record = _check(task, progress)
                if task.record is None:
                    start(task)
                    teacher_task = (task.ref,)
                checkpoints[seed]["nominal"] = task.checkpoint
            for name, settings in phase2_jobs(cfg, checkpoints[seed]).items():
                task = TrainingTask(seed, name, "robust", folder / name,
                                    training_overrides(folder / name, settings, common2))
                tasks[seed].append(task)
                if not teacher_task:  # the teacher exists: the stage can be checked now
                    task.record = _check(task, progress)
                if task.record is None:
                    start(task, teacher_task)
                checkpoints[seed][name] = task.checkpoint

        results: dict[int, tuple[list[dict], dict]] = {}

        def finish(seed: int) -> None:  # all of the seed's trainings are recorded: its selection, its sweep
            records = [t.record for t in tasks[seed]]
            records += select_stages(cfg, root, seed, [t.name for t in tasks[seed] if t.recipe == "robust"],
                                     checkpoints[seed], progress)
            records.append(evaluation_stage(f"seed{seed}/eval", root / f"seed{seed}" / "eval",
                                            *evaluation_args(cfg, seed, checkpoints[seed], policies), log=log,
                                            progress=progress))
            results[seed] = records, checkpoints[seed]

        running = {t.ref: t for seed in seeds for t in tasks[seed] if t.ref is not None}
        try:
            for seed in seeds:
                if all(t.record is not None for t in tasks[seed]):
                    finish(seed)
            while running:
                ready, _ = ray.wait(list(running), num_returns=1)
                task = running.pop(ready[0])
                task.record = _record(task, ray.get(ready[0]))  # a failed task raises its error here
                if progress is not None:
                    progress.finished(task.label)
                if all(t.record is not None for t in tasks[task.seed]):
                    finish(task.seed)
        except BaseException:  # a failed stage or Ctrl-C: stop the others (their checkpoints stay)
            for ref in running:
                ray.cancel(ref, force=True)
            raise
        return {seed: results[seed] for seed in seeds}
