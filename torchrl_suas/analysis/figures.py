"""Matplotlib figures of evaluation summaries (the paper's Figs. 1, 3 and 5; Fig. 4, a rollout's
snapshot, is :func:`torchrl_suas.experiments.report.figure_4`).

matplotlib (and :mod:`torchrl_suas.envs.render`, which imports it) is imported inside the functions
that draw: it is slow to import, and only a run that draws a figure needs it.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["figure_1", "figure_3", "figure_5", "figure_strongest", "plot_safety_vs_r"]


def _band(pts: list[dict], metric: str):
    """The mean's 95% bootstrap CI where the summary has it, else mean ± one standard error."""
    mean = [s[f"{metric}_mean"] for s in pts]
    if all(f"{metric}_ci_lo" in s for s in pts):
        return mean, [s[f"{metric}_ci_lo"] for s in pts], [s[f"{metric}_ci_hi"] for s in pts], "95% CI of the mean"
    sem = [s.get(f"{metric}_sem", float("nan")) for s in pts]
    sem = [0.0 if e != e else e for e in sem]
    return mean, [m - e for m, e in zip(mean, sem)], [m + e for m, e in zip(mean, sem)], "mean ± s.e."


def plot_safety_vs_r(summary: list[dict], path: Path, title: str = "Safety under GPS corruption",
                     label_key: str = "policy") -> Path:
    """NMAC events, minimum separation and delay vs R, one line per ``label_key`` value, with the
    mean's confidence band (never below zero for counts: a CI, not ± std)."""
    import matplotlib  # imported only to draw: slow to import, not needed to load the package

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    band_name = ""
    for label in dict.fromkeys(s[label_key] for s in summary):
        pts = sorted((s for s in summary if s[label_key] == label), key=lambda s: s["R"])
        r = [s["R"] for s in pts]
        for ax, metric, ylabel in ((axes[0], "nmac_events", "NMAC events / episode"),
                                   (axes[1], "min_separation", "minimum separation [m]"),
                                   (axes[2], "mean_delay", "mean delay per completed flight [s]")):
            mean, lo, hi, band_name = _band(pts, metric)
            line, = ax.plot(r, mean, marker="o", ms=3, label=label)
            ax.fill_between(r, lo, hi, color=line.get_color(), alpha=0.2)
            ax.set_xlabel("corruption probability R")
            ax.set_ylabel(ylabel)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{title} (bands: {band_name})")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def figure_1(path: Path, scenario) -> Path:
    """Fig. 1: the route network and vertiports of ``scenario``."""
    from torchrl_suas.envs.render import route_map  # matplotlib: see the module docstring

    fig = route_map(scenario)
    fig.savefig(path, dpi=120)
    return path


def figure_3(summary: list[dict], path: Path) -> Path:
    """Fig. 3: the nominal and robust policies' safety against R."""
    subset = [s for s in summary if s["policy"] in ("nominal", "robust")]
    return plot_safety_vs_r(subset, path, title="Fig. 3: nominal vs robust under first-order GPS corruption")


def figure_5(summary: list[dict], path: Path) -> Path:
    """Fig. 5: the ablation variants (``robust`` drawn as ``full``) against R."""
    names = {"robust": "full", "inv_only": "inv_only", "anchor_only": "anchor_only", "neither": "neither"}
    subset = [dict(s, policy=names[s["policy"]]) for s in summary if s["policy"] in names]
    return plot_safety_vs_r(subset, path, title="Fig. 5: ablation of the invariance and anchor terms")


def figure_strongest(cells: list[dict], path: Path, policies=("nominal", "robust", "neither")) -> Path:
    """Safety against R under the strongest attack of the suite (``attack="strongest"`` cells), one
    line per policy and action mode, with the 95% CI of the mean pooled over the training seeds."""
    subset = [dict(s, line=f"{s['policy']} ({s['action_mode']})") for s in cells
              if s["attack"] == "strongest" and s["policy"] in policies]
    seeds = max((int(s.get("seeds", 1)) for s in subset), default=0)
    return plot_safety_vs_r(subset, path, label_key="line",
                            title=f"Strongest attack, {seeds} training seed(s) pooled")
