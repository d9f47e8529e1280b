"""One colour per aircraft on the monitor: the stack's palette (mission/palette.py), by id, so
aircraft ``k`` has the same colour on the page as in every figure and report. The palette's
black is drawn white here: black is invisible on the monitor's dark map.
"""

from __future__ import annotations

from mission.palette import OKABE_ITO as PALETTE
from mission.palette import palette_index

OKABE_ITO_BLACK = "#000000"
ON_DARK = "#FFFFFF"  # the palette's black, on the dark map
OKABE_ITO = tuple(ON_DARK if c == OKABE_ITO_BLACK else c for c in PALETTE)


def aircraft_colour(aircraft_id: int) -> str:
    """The colour of aircraft ``aircraft_id`` (1..250): by id, so it never changes while flying."""
    return OKABE_ITO[palette_index(aircraft_id)]
