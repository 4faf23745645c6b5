"""``torchrl-suas export-scenario seed=<int> episode=<int> out=<file>.scn``: one episode as a BlueSky scenario.

Writes one BlueSky ``.scn`` file, no run folder (:func:`torchrl_suas.envs.bluesky.export_scenario`):
the route network (``DEFWPT``), each flight's ``CRE`` at its spawn time with its route (``ADDWPT``),
``DT``, ``ASAS ON``, ``ZONER`` / ``ZONEDH``. The traffic is drawn by ``AirspaceEnv`` itself: airspace
``episode`` of ``AirspaceEnv(env, batch_size=[batch], seed=seed)``, the way ``evaluate`` seeds a
rollout (``seed = eval_seed + start``, ``episode`` = index in that batch of ``batch`` airspaces).

- ``out`` must end in ``.scn``; an existing ``out`` is refused unless ``overwrite=true``; a missing
  parent folder is made. Writing the file needs no BlueSky; running it needs the ``[bluesky]`` extra
  (``bluesky-simulator``): ``IC <absolute path of out>`` in BlueSky (a relative path is looked up in
  BlueSky's own scenario folder).
- ``env.*``: the airspace (``ScenarioConfig`` overrides, e.g. ``env.horizon=300``).

Every bad value is a config error naming its key before anything is written.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from torchrl_suas.runs.config import check, scenario

__all__ = ["ExportScenarioConfig", "run"]


@dataclass
class ExportScenarioConfig:
    seed: int = 0  # seed of the AirspaceEnv that draws the traffic (evaluate: eval_seed + chunk offset)
    episode: int = 0  # which airspace of the seeded batch, 0 <= episode < batch
    batch: int = 1  # airspaces in that seeded batch (the traffic of one depends on the batch size)
    out: str = ""  # the .scn file to write
    overwrite: bool = False  # replace an existing out
    env: dict = field(default_factory=dict)  # ScenarioConfig overrides: the airspace

    def __post_init__(self):
        check(isinstance(self.seed, int) and self.seed >= 0, "seed", "an int >= 0", self.seed)
        check(isinstance(self.batch, int) and self.batch >= 1, "batch", "an int >= 1", self.batch)
        check(isinstance(self.episode, int) and 0 <= self.episode < self.batch, "episode",
              f"an int in [0, batch = {self.batch})", self.episode)
        check(bool(self.out), "out", "the file to write, e.g. out=episode.scn", self.out)
        out = Path(self.out)
        check(out.suffix == ".scn", "out", "a file name ending in .scn", self.out)
        check(not out.exists() or (self.overwrite and out.is_file()), "out",
              "a file that does not exist yet (overwrite=true replaces an existing file)", self.out)
        self.scenario()

    def scenario(self):
        return scenario(self)


def run(cfg: ExportScenarioConfig) -> dict:
    """Write ``cfg.out``; returns ``out``, ``flights``, ``deferrals``, ``lines`` and the first/last spawn time."""
    from torchrl_suas.envs.bluesky import export_scenario

    airspace = cfg.scenario()
    schedule = export_scenario(airspace, cfg.out, seed=cfg.seed, episode=cfg.episode, batch_size=cfg.batch)
    times = [f.time for f in schedule.flights]
    lines = sum(1 for _ in Path(cfg.out).open())
    print(f"wrote {cfg.out}: BlueSky scenario of airspace {cfg.episode} of a batch of {cfg.batch} seeded {cfg.seed}, "
          f"{len(times)} flights" + (f" spawned at {times[0]:g}-{times[-1]:g} s" if times else "")
          + f", {airspace.horizon} s, {schedule.deferrals} deferred arrivals; "
          f"run it in BlueSky with IC {Path(cfg.out).resolve()}")
    return {"out": str(cfg.out), "flights": len(times), "deferrals": schedule.deferrals, "lines": lines,
            "first_spawn": times[0] if times else None, "last_spawn": times[-1] if times else None}

