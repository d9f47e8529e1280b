"""What an integration run returns: final state, convergence bookkeeping, optional traces."""

from dataclasses import dataclass, field

import numpy as np


@dataclass
class BatchResult:
    duration_s: float
    dt_s: float
    x: np.ndarray  # (N,) final state
    y: np.ndarray
    gamma: np.ndarray
    turn_rate: np.ndarray  # (N,) applied command at the final time
    radius: np.ndarray  # (N,) distance to target at the final time
    last_out_s: np.ndarray  # (N,) last sample time outside the 1% band (-1: never)
    saturated_s: np.ndarray  # (N,) time spent with the command clipped
    trace_t: np.ndarray | None = None  # (K,)
    trace_x: np.ndarray | None = None  # (K, N)
    trace_y: np.ndarray | None = None
    trace_u: np.ndarray | None = None
    trace_demand: np.ndarray | None = None
    trace_airspeed: np.ndarray | None = None  # (K, N), wind runs only
    trace_ground_speed: np.ndarray | None = None
    wind_books: tuple | None = None  # mission.sim.wind_setup.WindBooks (wind runs only)
    wind_window: tuple | None = None  # mission.sim.wind_setup.Window
    ground_speed: np.ndarray | None = None  # (N,) final ground speed (wind runs only)
    _convergence: tuple | None = field(default=None, repr=False, compare=False)

    def converged(self) -> np.ndarray:
        """In band over the whole last 10% of the run (docs/reference/summary.md#convergence)."""
        return self.last_out_s < 0.9 * self.duration_s - 1e-9

    def t_converged(self) -> np.ndarray:
        """When each vehicle entered the band for good (nan if it did not converge)."""
        t = np.where(self.last_out_s < 0, 0.0, self.last_out_s + self.dt_s)
        return np.where(self.converged(), t, np.nan)

    def convergence(self) -> tuple[np.ndarray, np.ndarray]:
        """``(converged(), t_converged())``, computed once per result (a Monte Carlo batch asks
        for it once per scenario)."""
        if self._convergence is None:
            self._convergence = (self.converged(), self.t_converged())
        return self._convergence
