"""One colour per aircraft, colour-blind safe: the Okabe-Ito palette, in its published order.

The figures use the same order (Okabe & Ito 2008; Wong, Nature Methods 8:441, 2011), so aircraft
``k`` has the same colour on the monitor and in a report. Black, the palette's first entry, is
left out: it is invisible on the monitor's dark map (and the figures keep it for annotations).
Seven colours repeat from aircraft 8 on; the label beside every marker, track and orbit tells
those apart.
"""

from __future__ import annotations

OKABE_ITO_BLACK = "#000000"
OKABE_ITO = (
    "#E69F00",  # orange
    "#56B4E9",  # sky blue
    "#009E73",  # bluish green
    "#F0E442",  # yellow
    "#0072B2",  # blue
    "#D55E00",  # vermillion
    "#CC79A7",  # reddish purple
)


def aircraft_colour(aircraft_id: int) -> str:
    """The colour of aircraft ``aircraft_id`` (1..250): by id, so it never changes while flying."""
    return OKABE_ITO[(int(aircraft_id) - 1) % len(OKABE_ITO)]
