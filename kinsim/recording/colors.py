"""The colours of workspace pictures, shared by the Rerun recording and the PNG figure.

Branch counts get discrete colours (viridis sampled at each count, so more branches read
brighter); continuous measures (manipulability) viridis from 0 to the map's best; counts
of orientations reached the same discrete scale as branches. matplotlib supplies the
colour maps (imported when a picture is made).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kinsim.model.transforms import FloatArray

UNREACHED = (235, 235, 235)
"""Colour of pixels outside the reached region (light grey)."""


def colormap(name: str = "viridis") -> Any:
    """A matplotlib colour map (matplotlib imported on first use)."""
    # matplotlib is heavy (~0.5 s): imported only when a picture is drawn.
    import matplotlib

    return matplotlib.colormaps[name]


def discrete_colors(levels: int) -> np.ndarray:
    """``(levels + 1, 3)`` uint8 colours for counts ``0..levels`` (0: :data:`UNREACHED`)."""
    cmap = colormap()
    out = np.empty((levels + 1, 3), dtype=np.uint8)
    out[0] = UNREACHED
    steps = np.linspace(0.0, 1.0, max(levels, 2))[:levels]
    out[1:] = np.round(np.asarray(cmap(steps))[:, :3] * 255).astype(np.uint8)
    return out


def measure_colors(values: FloatArray, top: float) -> np.ndarray:
    """``(N, 3)`` uint8 viridis colours of ``values`` on ``[0, top]`` (NaN: unreached)."""
    v = np.asarray(values, dtype=float)
    scale = top if np.isfinite(top) and top > 0 else 1.0
    rgb = np.asarray(colormap()(np.clip(np.nan_to_num(v, nan=0.0) / scale, 0.0, 1.0)))
    out = np.round(rgb[..., :3] * 255).astype(np.uint8)
    out[np.isnan(v)] = UNREACHED
    return out


def count_colors(counts: np.ndarray, levels: int) -> np.ndarray:
    """``(..., 3)`` uint8 colours of integer counts ``0..levels`` (negative: unreached)."""
    table = discrete_colors(levels)
    c = np.asarray(counts)
    return np.where(
        (c < 0)[..., None], np.array(UNREACHED, dtype=np.uint8), table[np.clip(c, 0, levels)]
    )
