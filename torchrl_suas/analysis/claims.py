"""The paper's published claims (Sec. IV, Fig. 3) next to a reproduction's numbers.

:func:`claims_section` is the ``## The paper's claims and ours`` table of ``report.md``: each claim
with our numbers from a summary (``policy``, ``R`` and the ``nmac_events`` / ``min_separation``
statistics of :func:`~torchrl_suas.analysis.tables.summarise` or
:func:`~torchrl_suas.analysis.tables.combine_seeds`) and a plain agree / differ verdict.
"""

from __future__ import annotations

__all__ = ["PAPER_CLAIMS", "claims_section"]

PAPER_CLAIMS = (
    "near-zero NMACs for the robust policy up to R ~ 0.35 (nominal: up to R ~ 0.25)",
    "at R = 0.95: about 18 NMACs per episode for the nominal policy against about 5 for the robust one",
    "comparable safety of both policies at R = 0",
)


def _closest(summary, policy, r):
    rows = [s for s in summary if s["policy"] == policy]
    return min(rows, key=lambda s: abs(s["R"] - r)) if rows else None


def _pairs(summary, lo: float, hi: float = 1.0):
    """(nominal, robust) summary rows at every R in [lo, hi] where both were evaluated."""
    nominal = {round(s["R"], 6): s for s in summary if s["policy"] == "nominal"}
    robust = {round(s["R"], 6): s for s in summary if s["policy"] == "robust"}
    return [(nominal[r], robust[r]) for r in sorted(set(nominal) & set(robust)) if lo - 1e-9 <= r <= hi + 1e-9]


def _verdict(ok: bool) -> str:
    return "**agree**" if ok else "**differ**"


def _direction(nominal: dict, robust: dict) -> str:
    better = robust["nmac_events_mean"] < nominal["nmac_events_mean"]
    return f"; robust {'safer' if better else 'less safe'} by {abs(nominal['nmac_events_mean'] - robust['nmac_events_mean']):.2f}"


def claims_section(summary: list[dict]) -> str:
    """Our numbers next to the paper's published claims, each with a plain agree / differ verdict."""
    lines = ["| claim (paper) | ours | verdict |", "|---|---|---|"]
    robust_low = [s for s in summary if s["policy"] == "robust" and s["R"] <= 0.35 + 1e-9]
    nominal_low = [s for s in summary if s["policy"] == "nominal" and s["R"] <= 0.25 + 1e-9]
    if robust_low:
        worst = max(robust_low, key=lambda s: s["nmac_events_mean"])
        nom = max(nominal_low, key=lambda s: s["nmac_events_mean"]) if nominal_low else None
        ours = (f"robust: at most {worst['nmac_events_mean']:.2f} NMAC/episode for R <= 0.35 (worst at R = "
                f"{worst['R']:.2f})" + (f"; nominal: at most {nom['nmac_events_mean']:.2f} for R <= 0.25" if nom else ""))
        lines.append(f"| {PAPER_CLAIMS[0]} | {ours} | {_verdict(worst['nmac_events_mean'] <= 0.2)} (<= 0.2) |")
    nom95, rob95 = _closest(summary, "nominal", 0.95), _closest(summary, "robust", 0.95)
    if nom95 and rob95:
        ok = rob95["nmac_events_mean"] < nom95["nmac_events_mean"]
        lines.append(f"| {PAPER_CLAIMS[1]} | at R = {nom95['R']:.2f}: nominal {nom95['nmac_events_mean']:.2f}, "
                     f"robust {rob95['nmac_events_mean']:.2f} NMAC/episode | {_verdict(ok)} on the ordering |")
    nom0, rob0 = _closest(summary, "nominal", 0.0), _closest(summary, "robust", 0.0)
    if nom0 and rob0:
        gap = abs(nom0["nmac_events_mean"] - rob0["nmac_events_mean"])
        sem = max(nom0.get("nmac_events_sem", 0.0) or 0.0, rob0.get("nmac_events_sem", 0.0) or 0.0)
        lines.append(f"| {PAPER_CLAIMS[2]} | at R = 0: nominal {nom0['nmac_events_mean']:.2f} ± "
                     f"{nom0['nmac_events_std']:.2f}, robust {rob0['nmac_events_mean']:.2f} ± "
                     f"{rob0['nmac_events_std']:.2f} NMAC/episode | {_verdict(gap <= sem)} (within one s.e. "
                     f"= {sem:.3f}{_direction(nom0, rob0) if gap > sem else ''}) |")
    high = _pairs(summary, 0.5)
    if high:
        fewer = [n["R"] for n, r in high if not r["nmac_events_mean"] < n["nmac_events_mean"]]
        wider = [n["R"] for n, r in high if not r["min_separation_mean"] > n["min_separation_mean"]]
        lines.append(f"| robust has strictly fewer NMACs than nominal at every R >= 0.5 (Fig. 3) | not at R = "
                     f"{', '.join(f'{x:.2f}' for x in fewer) or '-'} | {_verdict(not fewer)} |")
        lines.append(f"| robust keeps a larger mean minimum separation at every R >= 0.5 (Fig. 3) | not at R = "
                     f"{', '.join(f'{x:.2f}' for x in wider) or '-'} | {_verdict(not wider)} |")
    return "\n".join(lines)
