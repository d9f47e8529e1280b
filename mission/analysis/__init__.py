"""The figures of a run (sim, swarm, report): one style (:mod:`.style`), what they mark
(:mod:`.marks`), the figures themselves (:mod:`.plots`, :mod:`.turn_rates`, :mod:`.graph`).
The edge of the stack (matplotlib, files): never imported by guidance."""

import matplotlib

matplotlib.use("Agg")  # files only; never needs a screen (set before any submodule loads pyplot)
