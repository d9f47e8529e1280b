"""Text labels at the right-hand end of horizontal lines, just outside the axes, moved apart so
they never overlap (expected radii, turn-rate limits)."""

from __future__ import annotations

import matplotlib.patheffects as pe
from matplotlib.colors import to_rgb
from matplotlib.transforms import blended_transform_factory

from mission.analysis.marks import spread
from mission.analysis.style import FONT_PT

LINE_GAP = 1.25  # label spacing, in lines of text
LIGHT_LUMINANCE = 0.75  # only the palette's yellow is this light


def text_colour_kwargs(colour) -> dict:
    """Text in the aircraft's colour; a light one (the palette's yellow) gets a thin dark outline
    so it stays readable on white."""
    r, g, b = to_rgb(colour)
    if 0.2126 * r + 0.7152 * g + 0.0722 * b > LIGHT_LUMINANCE:
        return dict(color=colour, path_effects=[pe.withStroke(linewidth=1.0, foreground="#333333")])
    return dict(color=colour)


def label_line_ends(ax, items, fontsize: float = FONT_PT - 0.5) -> list:
    """``items``: (y in data units, text, colour). Labels go at x just right of the axes, at their
    line's height where room allows. Call after the y-limits are final."""
    if not items:
        return []
    lo, hi = ax.get_ylim()
    height_in = ax.figure.get_size_inches()[1] * ax.get_position().height
    gap = LINE_GAP * fontsize / 72.0 / height_in  # axes fraction per label
    want = [(y - lo) / (hi - lo) for y, _, _ in items]
    placed = spread(want, gap, 0.0, 1.0)
    trans = blended_transform_factory(ax.transAxes, ax.transAxes)
    texts = []
    for (_, text, colour), yf in zip(items, placed):
        texts.append(
            ax.text(1.01, yf, text, transform=trans, ha="left", va="center", fontsize=fontsize,
                    clip_on=False, **text_colour_kwargs(colour))
        )  # fmt: skip
    return texts
