"""Saving figures: PNG and PDF side by side, atomically, and a PNG in memory for the HTML report."""

from __future__ import annotations

import io
from pathlib import Path

from irlbench.common.files import atomic_write


def save_figure(fig, out: Path) -> list[Path]:
    """Write a figure as PNG and PDF next to each other and close it."""
    import matplotlib.pyplot as plt

    out = Path(out)
    paths = [out.with_suffix(".png"), out.with_suffix(".pdf")]
    try:
        for p in paths:  # atomic: a kill mid-write leaves the previous figure, never half of one
            atomic_write(p, lambda f, fmt=p.suffix[1:]: fig.savefig(f, dpi=120, format=fmt), binary=True)
    finally:
        plt.close(fig)
    return paths


def figure_png(fig, dpi: int = 110) -> bytes:
    """A figure as PNG bytes (for a page that embeds its images), closed afterwards."""
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    try:
        fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)
    return buffer.getvalue()
