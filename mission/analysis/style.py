"""One look for every figure: the colour-blind-safe palette, one colour and marker per aircraft,
the font sizes, and legends that sit outside the data.

Every figure of the stack (sim, swarm, report, sweep) takes its colours from here, so aircraft 3
is the same colour on its track, its start and convergence markers, its expected orbit, its
turn-rate limits and its labels, in every figure.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt  # the package's __init__ has chosen Agg

from mission.analysis.marks import bank_label, damaged_ids
from mission.palette import OKABE_ITO, palette_index

# The stack's one palette (mission/palette.py): the monitor colours aircraft the same way.
PALETTE = OKABE_ITO
# Beyond eight aircraft the colours repeat: the k-th round of the palette changes the track's
# linestyle and the marker, so no two aircraft share both.
LINESTYLES = ("-", (0, (5, 1.5)), (0, (1, 1)), (0, (5, 1.5, 1, 1.5)))
MARKERS = ("o", "s", "^", "v", "P", "h", "<", ">")
DAMAGED_MARKER = "X"  # reserved: never in MARKERS, so "X" always means "damaged"
NEUTRAL = "#4D4D4D"  # legend keys that explain an encoding rather than name an aircraft

FONT_PT = 10.0
LEGEND_PT = 9.5  # >= 9 pt: readable when the figure is shown at ~800 px wide
DPI = 150


@dataclass(frozen=True)
class AircraftStyle:
    id: int
    colour: str
    linestyle: object
    marker: str
    label: str  # "3 follower (damaged: 35°/12°)"
    damaged: bool


def aircraft_styles(plan) -> list[AircraftStyle]:
    """One style per aircraft, in plan order (the order of the traces' columns)."""
    broken = damaged_ids(plan.scenario.vehicles)
    out = []
    for vp in plan.vehicles:
        spec = plan.scenario.vehicle(vp.id)
        colour = PALETTE[palette_index(vp.id)]  # by id, as on the monitor
        rnd = (vp.id - 1) // len(PALETTE)
        damaged = vp.id in broken
        label = f"{vp.id} {vp.role}"
        if damaged:
            label += f" (damaged: {bank_label(spec.bank_limits_deg)})"
        out.append(
            AircraftStyle(
                id=vp.id,
                colour=colour,
                linestyle=LINESTYLES[rnd % len(LINESTYLES)],
                marker=DAMAGED_MARKER if damaged else MARKERS[rnd % len(MARKERS)],
                label=label,
                damaged=damaged,
            )
        )
    return out


@contextlib.contextmanager
def figure_style():
    """The fonts and spines every figure shares."""
    rc = {
        "font.size": FONT_PT,
        "axes.titlesize": FONT_PT + 1,
        "axes.labelsize": FONT_PT,
        "xtick.labelsize": FONT_PT - 0.5,
        "ytick.labelsize": FONT_PT - 0.5,
        "legend.fontsize": LEGEND_PT,
        "legend.title_fontsize": LEGEND_PT,
        "axes.spines.top": False,
        "axes.spines.right": False,
        "axes.grid": True,
        "grid.color": "#E5E5E5",
        "grid.linewidth": 0.6,
        "axes.axisbelow": True,
        "axes.prop_cycle": matplotlib.cycler(color=list(PALETTE)),
    }
    with plt.rc_context(rc):
        yield


def marker_kwargs(style: AircraftStyle, filled: bool, size: float = 9.0) -> dict:
    """Start markers are filled in the aircraft's colour, convergence markers hollow (white face,
    thick coloured edge), so "filled = start, hollow = converged" reads the same in every figure."""
    if filled:
        return dict(marker=style.marker, ms=size, mfc=style.colour, mec="black", mew=0.8, ls="none", clip_on=False)
    return dict(marker=style.marker, ms=size, mfc="white", mec=style.colour, mew=2.0, ls="none", clip_on=False)


def judged_band(scenario) -> float:
    """The distance band the summary judges ``scenario`` by: 1% in still or steady air, wider with
    turbulence (docs/guides/wind.md)."""
    from mission.sim.problem import TURBULENCE_BAND

    return TURBULENCE_BAND[scenario.wind.turbulence] if scenario.wind is not None else 0.01


def encoding_handles(styles, with_orbit: bool = False, band: float = 0.01) -> list:
    """Legend keys for what the marks mean (not which aircraft), drawn in a neutral grey; the
    damaged-aircraft key only when one of ``styles`` is. ``band``: the one the summary judged by
    (1% in still or steady air, wider with turbulence: docs/guides/wind.md)."""
    from matplotlib.lines import Line2D

    keys = [
        Line2D([], [], marker="o", ms=8, mfc=NEUTRAL, mec="black", mew=0.8, ls="none", label="start"),
        Line2D(
            [],
            [],
            marker="o",
            ms=8,
            mfc="white",
            mec=NEUTRAL,
            mew=2.0,
            ls="none",
            label=f"converged ({100 * band:g}% band)",
        ),
    ]
    if any(s.damaged for s in styles):
        keys.append(
            Line2D([], [], marker=DAMAGED_MARKER, ms=8, mfc=NEUTRAL, mec="black", ls="none", label="damaged aircraft")
        )
    if with_orbit:
        keys.append(Line2D([], [], color=NEUTRAL, ls="--", lw=2.0, label="expected orbit R_i"))
    return keys


def legend_beside(ax, handles, title: str | None = None):
    """A legend to the right of ``ax``, outside its data area (the figure is saved 'tight')."""
    return ax.legend(
        handles=handles,
        title=title,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        borderaxespad=0.0,
        frameon=False,
        alignment="left",
    )


def legend_below(ax, aircraft, keys=(), ncol: int = 3):
    """Legends under ``ax`` (below its x label), outside its data area: the aircraft in ``ncol``
    columns read across (1, 2, 3 on the first row), then the keys of the marks in one row under
    them. Returns the aircraft legend (``ax.get_legend()``); the keys' is an extra artist."""
    from matplotlib.legend import Legend

    ordered = [h for i in range(ncol) for h in aircraft[i::ncol]]  # matplotlib fills column-major
    first = ax.legend(
        handles=ordered, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=ncol, frameon=False,
        columnspacing=1.4, handletextpad=0.5,
    )  # fmt: skip
    if keys:
        fig = ax.figure
        fig.canvas.draw()  # the first legend's height is known only once drawn
        box = first.get_window_extent().transformed(ax.transAxes.inverted())
        second = Legend(
            ax, list(keys), [h.get_label() for h in keys], loc="upper center", bbox_to_anchor=(0.5, box.y0 - 0.01),
            ncol=min(len(keys), 3), frameon=False, columnspacing=1.4, handletextpad=0.5,
        )  # fmt: skip
        ax.add_artist(second)
        second.set_clip_on(False)  # add_artist clips to the axes, and this legend is outside them
    return first


def aircraft_handles(styles, suffix=None) -> list:
    """One legend key per aircraft: its line and its marker, with ``suffix(style)`` appended."""
    from matplotlib.lines import Line2D

    return [
        Line2D(
            [],
            [],
            color=s.colour,
            ls=s.linestyle,
            lw=2.0,
            marker=s.marker,
            ms=7,
            mfc=s.colour,
            mec="black",
            label=s.label + (suffix(s) if suffix else ""),
        )  # fmt: skip
        for s in styles
    ]


def save(fig, path: Path) -> Path:
    """PNG at :data:`DPI`; 'tight' so legends and direct labels outside the axes are kept."""
    path = Path(path)
    fig.savefig(path, dpi=DPI, bbox_inches="tight", pad_inches=0.15, facecolor="white")
    plt.close(fig)
    return path


def distinct(colours) -> bool:
    """No two colours the same (after normalising their spelling)."""
    from matplotlib.colors import to_hex

    hexes = [to_hex(c) for c in colours]
    return len(set(hexes)) == len(hexes)
