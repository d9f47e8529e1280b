"""One planned scenario (or many) through an engine, to summaries."""

from mission.plan import Plan
from mission.sim.problem import problem_from_plans
from mission.sim.summary import summarise_batch

MAX_TRACE_ROWS = 3000
# The engine `mission sim`, `mission sweep` and `mission check` fly when none is named: the SIMD
# lanes kernel (equal to the numpy reference to ~1e-12, faster than "numba", which stays selectable).
DEFAULT_ENGINE = "lanes"
ENGINES = ("lanes", "numba", "numpy")


def engine_function(name: str):
    if name == "lanes":
        from mission.sim.lanes_engine import integrate_lanes

        return integrate_lanes
    if name == "numpy":
        from mission.sim.numpy_engine import integrate_numpy

        return integrate_numpy
    from mission.sim.numba_engine import integrate_numba

    return integrate_numba


def simulate(plan: Plan, duration_s: float, dt_s: float, engine=DEFAULT_ENGINE, traces=False, progress=None):
    """Run one scenario; return (summary dict, BatchResult)."""
    problem = problem_from_plans([plan])
    n_steps = int(round(duration_s / dt_s))
    every = max(1, n_steps // MAX_TRACE_ROWS) if traces else 0
    result = engine_function(engine)(problem, duration_s, dt_s, trace_every=every, progress=progress)
    return summarise_batch(plan, result), result


def simulate_many(plans: list[Plan], duration_s: float, dt_s: float, engine=DEFAULT_ENGINE, progress=None):
    """Run many independent scenarios in one batch; return their summaries (Monte Carlo)."""
    problem = problem_from_plans(plans)
    result = engine_function(engine)(problem, duration_s, dt_s, progress=progress)
    summaries, offset = [], 0
    for plan in plans:
        summaries.append(summarise_batch(plan, result, offset))
        offset += len(plan.vehicles)
    return summaries
