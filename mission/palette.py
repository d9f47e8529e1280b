"""The one palette of the stack: aircraft ``k`` has the same colour in every figure and on the
live monitor, so an operator reads a report and the page alike.

Okabe & Ito (2008), "Color Universal Design" (Wong, Nature Methods 8:441, 2011): distinguishable
under the common colour-vision deficiencies. Aircraft take the colours by id, in this order;
beyond eight the colours repeat (the figures then change linestyle and marker, the monitor's
label beside every marker tells them apart). Pure: no plotting library.
"""

from __future__ import annotations

OKABE_ITO = (
    "#0072B2",  # blue
    "#E69F00",  # orange
    "#009E73",  # bluish green
    "#CC79A7",  # reddish purple
    "#56B4E9",  # sky blue
    "#D55E00",  # vermillion
    "#F0E442",  # yellow
    "#000000",  # black
)


def palette_index(aircraft_id: int) -> int:
    """Aircraft ``aircraft_id``'s (1..250) place in :data:`OKABE_ITO`: by id, never by order."""
    return (int(aircraft_id) - 1) % len(OKABE_ITO)
