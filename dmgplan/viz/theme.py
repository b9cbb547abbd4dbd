"""matplotlib plumbing of every figure: the fixed style, colours, figures, deterministic PNG bytes.
"""

from __future__ import annotations

import contextlib
import io
import logging
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from dmgplan.core.jsonio import atomic_write
from dmgplan.core.palette import COMPONENT_COLORS, GRIPPER_COLORS, PENALISED_COLOR, VIOLATION_COLOR  # noqa: F401
from dmgplan.errors import InputError

LOG = logging.getLogger("dmgplan")

VIZ_HINT = "pip install 'dmgplan[viz]'"
"""How to get matplotlib (named in the error when it is missing)."""

DPI = 150
"""Resolution of every PNG written by this module."""



STYLE: dict[str, Any] = {
    "font.family": "DejaVu Sans",
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 9.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "legend.fontsize": 7.5,
    "legend.framealpha": 0.9,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "figure.dpi": DPI,
    "savefig.dpi": DPI,
    "savefig.bbox": "standard",
    "path.simplify": False,
    "svg.hashsalt": "dmgplan",
}
"""The fixed style (on top of matplotlib's defaults, whatever the user's matplotlibrc says)."""


# ---------------------------------------------------------------------------- matplotlib plumbing
def require_matplotlib():
    """Import matplotlib (without pyplot) or say how to install it.

    Returns
    -------
    module
        The ``matplotlib`` package.

    Raises
    ------
    InputError
        When matplotlib is not installed (the CLI prints one line and exits with code 2).
    """
    try:
        import matplotlib
        import matplotlib.figure  # noqa: F401
        import matplotlib.style  # noqa: F401
    except ImportError:
        raise InputError(f"figures need matplotlib, which is not installed: {VIZ_HINT}") from None
    return matplotlib


@contextlib.contextmanager
def style() -> Iterator[None]:
    """Context in which figures are created and saved: matplotlib's defaults plus :data:`STYLE`."""
    mpl = require_matplotlib()
    with mpl.style.context(["default", STYLE]):
        yield


def new_figure(width: float, height: float, nrows: int = 1, ncols: int = 1, **subplot_kw):
    """A figure (not managed by pyplot) and its axes, in the fixed style.

    Parameters
    ----------
    width, height : float
        Size in inches (at :data:`DPI`, 150 pixels per inch).
    nrows, ncols : int
        Grid of axes; ``subplot_kw`` goes to :meth:`matplotlib.figure.Figure.subplots`.

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : Axes or ndarray of Axes
    """
    require_matplotlib()
    from matplotlib.figure import Figure

    with style():
        fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
        axes = fig.subplots(nrows, ncols, squeeze=True, **subplot_kw)
    return fig, axes


def png_bytes(fig) -> bytes:
    """Render a figure as PNG bytes at :data:`DPI`, without a ``Software`` or time stamp entry."""
    buf = io.BytesIO()
    with style():
        fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    return buf.getvalue()


FIGURE_FORMATS = (".png", ".svg", ".pdf")
"""Suffixes of the figure files :func:`figure_bytes` writes."""


def figure_bytes(fig, suffix: str = ".png") -> bytes:
    """Render a figure as PNG, SVG or PDF bytes (by ``suffix``) without time stamps: the same figure, the same bytes."""
    if suffix == ".png":
        return png_bytes(fig)
    import matplotlib

    buf = io.BytesIO()
    meta = {"Date": None} if suffix == ".svg" else {"CreationDate": None, "ModDate": None}
    with style(), matplotlib.rc_context({"svg.hashsalt": "dmgplan"}):
        fig.savefig(buf, format=suffix[1:], dpi=DPI, metadata=meta)
    return buf.getvalue()


def png_size(data: bytes) -> tuple[int, int]:
    """Width and height (pixels) of PNG bytes, from the IHDR chunk."""
    if data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        raise InputError("not a PNG file")
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def save_png(fig, path: str | Path) -> Path:
    """Write a figure as PNG (atomically) and return the path."""
    return atomic_write(path, png_bytes(fig))
