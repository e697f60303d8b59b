"""What the reports' figures share: matplotlib without a display, a caption naming the scale,
and the seed folders of an experiment."""

from __future__ import annotations

from pathlib import Path

from sb3_tsc.reproduce.tables import BASELINES

SCHEMES = ("idql", "s2rl", "s2r2l")
CONTROLLERS = BASELINES
SERIES = [("avg_delay_s", "average delay (s)"), ("queue_veh", "queued vehicles"), ("fuel_ml_s", "fuel rate (ml/s)")]


def pyplot():
    """matplotlib's pyplot, drawing to files only."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, title: str, caption: str, path: Path, dpi: int = 110) -> Path:
    """Title, a caption naming the scale, tight layout, PNG."""
    plt = pyplot()
    fig.suptitle(title)
    fig.text(0.5, 0.005, caption, ha="center", va="bottom", fontsize=7, wrap=True)
    fig.tight_layout(rect=(0, 0.05, 1, 0.95))
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def seed_dirs(folder: Path) -> list[Path]:
    """The ``seed*`` folders of ``folder``, in order."""
    return sorted(p for p in Path(folder).glob("seed*") if p.is_dir())
