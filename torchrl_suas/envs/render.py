"""Matplotlib drawings of the airspace: the route map (paper Fig. 1) and a traffic snapshot (Fig. 4)."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import torch  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402

from torchrl_suas.envs.config import ScenarioConfig  # noqa: E402

MS_TO_KNOTS = 1.0 / 0.514444
CONFLICT_COLOR = "gold"
NOMINAL_COLOR = "limegreen"


def draw_routes(ax, config: ScenarioConfig, highlight=("WP1", "WP7")) -> None:
    """Routes as polylines with labelled waypoints; the crossing (WP1) and merge (WP7) in red."""
    colors = ("tab:blue", "tab:purple", "tab:brown", "tab:gray")
    for i, route in enumerate(config.network.routes):
        xs, ys = zip(*route.waypoints)
        ax.plot(xs, ys, "-", color=colors[i % len(colors)], lw=1.5, alpha=0.6, label=f"route {route.name}")
    for label, (x, y) in config.network.waypoint_positions().items():
        special = {"WP1": "red", "WP7": "lightcoral"}.get(label) if label in highlight else None
        ax.plot(x, y, "o", ms=9 if special else 5, color=special or "black", zorder=3)
        ax.annotate(label, (x, y), textcoords="offset points", xytext=(6, 6), fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")


def route_map(config: ScenarioConfig | None = None):
    """The paper's Fig. 1: routes, waypoint labels, the crossing at WP1 and the merge at WP7."""
    config = ScenarioConfig() if config is None else config
    fig, ax = plt.subplots(figsize=(8, 4.5))
    draw_routes(ax, config)
    lengths = ", ".join(f"{r.name}: {r.length / 1000:.2f} km" for r in config.network.routes)
    ax.set_title(f"Airspace (route lengths {lengths})")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return fig


def _triangle(x: float, y: float, psi: float, size: float) -> Polygon:
    nose = (x + size * math.cos(psi), y + size * math.sin(psi))
    left = (x + 0.6 * size * math.cos(psi + 2.5), y + 0.6 * size * math.sin(psi + 2.5))
    right = (x + 0.6 * size * math.cos(psi - 2.5), y + 0.6 * size * math.sin(psi - 2.5))
    return Polygon([nose, left, right], closed=True)


def render_airspace(env, env_index: int = 0, title: str | None = None):
    """A traffic snapshot of one airspace of ``env`` drawn like the paper's Fig. 4.

    Aircraft are triangles pointing along their heading, with separation circles of radius
    ``d_r / 2`` (two circles overlap exactly when the pair is in loss of separation, d < d_r).
    An aircraft is yellow when another aircraft is within ``d_r`` (approaching or in loss of
    separation), green otherwise. Labels: flight ID, speed in knots, altitude in ft.
    """
    cfg: ScenarioConfig = env.config
    snap = env.snapshot(env_index)
    fig, ax = plt.subplots(figsize=(10, 5.5))
    draw_routes(ax, cfg)
    pos = snap["pos"]
    if len(pos) > 1:
        d = torch.cdist(pos, pos) + torch.eye(len(pos)) * 1e9
        in_conflict = (d.min(1).values <= cfg.detection_radius).tolist()
    else:
        in_conflict = [False] * len(pos)
    for k in range(len(pos)):
        x, y = pos[k].tolist()
        color = CONFLICT_COLOR if in_conflict[k] else NOMINAL_COLOR
        ax.add_patch(Circle((x, y), cfg.detection_radius / 2, fill=False, ec=color, lw=0.8, alpha=0.8))
        tri = _triangle(x, y, float(snap["psi"][k]), size=120.0)
        tri.set_facecolor(color)
        tri.set_edgecolor("black")
        tri.set_zorder(4)
        ax.add_patch(tri)
        label = f"UAS{int(snap['flight_id'][k])}\n{float(snap['speed'][k]) * MS_TO_KNOTS:.0f} kt\n{cfg.altitude_ft:.0f} ft"
        ax.annotate(label, (x, y), textcoords="offset points", xytext=(8, -4), fontsize=6)
    ax.set_title(title or f"t = {snap['time']:.0f} s, {len(pos)} aircraft")
    fig.tight_layout()
    return fig
