"""How the paper report's figures are written: plain log ticks, the layout, and the last build's figures reused."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..figures import from_cache

# pyplot after ..figures, which selects the file-only backend first.
import matplotlib.pyplot as plt  # noqa: E402,I001
from matplotlib.ticker import FuncFormatter  # noqa: E402

if TYPE_CHECKING:  # types only
    from matplotlib.axis import Axis
    from matplotlib.figure import Figure

__all__ = ["plain_log", "save_figure"]


def plain_log(axis: Axis) -> None:
    """Log-axis tick labels as plain numbers (0.5, 2, 10), minor ones too when a decade is not spanned."""
    fmt = FuncFormatter(lambda v, _: f"{v:g}")
    axis.set_major_formatter(fmt)
    lo, hi = axis.get_view_interval()
    if hi / max(lo, 1e-300) < 20:
        axis.set_minor_formatter(fmt)


def save_figure(fig: Figure, path: Path, legend: list | None = None, bottom: float = 0.0) -> Path:
    """Write and close ``fig``; ``legend`` handles go in a strip of height ``bottom``
    (figure fraction) below the panels, added after the layout so it does not squeeze them.
    A figure drawn from the same data in the last build is copied instead (:func:`from_cache`)."""
    if from_cache(path):
        plt.close(fig)
        return path
    fig.tight_layout(rect=(0, bottom, 1, 1))
    if legend:
        fig.legend(handles=legend, loc="lower center", ncol=3, bbox_to_anchor=(0.5, 0.0))
    fig.savefig(path)
    plt.close(fig)
    return path
