"""The two matplotlib steps every picture shares: a figure that never opens a window, and
a PNG written atomically (:mod:`bracketalg.fileio`).  Pictures themselves live with their
stage: :mod:`bracketalg.evaluators.plots`, :mod:`bracketalg.geometry.plots`."""

from __future__ import annotations

import io
import os
from pathlib import Path

from bracketalg.fileio import atomic_write_bytes

__all__ = [
    "new_figure",
    "save_png",
]


def new_figure(*args, **kwargs):
    """``(pyplot, figure)`` on the Agg backend (files only); needs the ``plot`` extra."""
    try:
        import matplotlib
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("pictures need matplotlib: pip install 'bracketalg[plot]'") from exc

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt, plt.figure(*args, **kwargs)


def save_png(plt, fig, path: str | os.PathLike, dpi: int = 110) -> Path:
    """Write ``fig`` as PNG to ``path`` atomically and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())
