"""`mission sweep`: convergence over a grid of gains and perturbed scenes (the paper's analysis
that nobody ran), through the batch kernel, spread over a Dask cluster."""

from mission.sweep.grid import SweepError, parse_grid
from mission.sweep.run import SweepSettings, run_sweep
from mission.sweep.scenes import perturbed_scenes

__all__ = ["SweepError", "SweepSettings", "parse_grid", "perturbed_scenes", "run_sweep"]
