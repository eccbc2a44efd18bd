"""Learning-curve figures."""
from __future__ import annotations

import csv
from pathlib import Path


def plot_learning_curve(eval_csv: str | Path, png: str | Path, *, title: str = "",
                        controller_success: float | None = None) -> Path:
    """Eval success vs env steps from an ``eval.csv`` (columns ``step``, ``success``) to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(eval_csv) as f:
        rows = list(csv.DictReader(f))
    steps = [int(r["step"]) for r in rows]
    success = [float(r["success"]) for r in rows]
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(steps, success, marker="o", label="policy (deterministic eval)")
    if controller_success is not None:
        ax.axhline(controller_success, color="k", linestyle="--", label="controller alone")
    ax.set(xlabel="env steps", ylabel="success rate", ylim=(-0.02, 1.02), title=title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(png, dpi=100)
    plt.close(fig)
    return Path(png)
