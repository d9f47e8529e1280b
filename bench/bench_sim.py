"""Batch simulator throughput, side by side in one run (not a test).

For N = 10, 1 000 and 10 000 vehicles (stacked 10-vehicle scenarios) it measures vehicle-steps
per second of the fused numba kernel, the numpy reference engine and a straightforward
per-vehicle Python loop of the same model (RK4, guidance at every stage), and prints ratios.
Then the same N in a steady 6 m/s wind with light turbulence through the numba kernel and, when
this tree has it, the SIMD-lanes kernel (mission.sim.lanes_engine), timed alternately in one
process so their ratio is fair on a loaded machine; the lanes kernel in still air likewise.
Then a Monte Carlo: 1 000 five-aircraft scenarios x 120 s at dt 0.01 through the kernel (and
through the lanes kernel), with the Python loop's rate on the same scenarios for the ratio.

    python bench/bench_sim.py [--reps 5] [--quick] [--json PATH]

Medians over --reps; the machine is shared and noisy, so read the ratios. ``--json`` figures:
``mvs`` (million vehicle-steps/s) ``{"numba"|"numpy"|"python": {"10"|"1000"|"10000": ...}}``,
``montecarlo_s`` (wall s, incl. summaries), ``montecarlo_scenarios``, ``montecarlo_converged``,
``montecarlo_python_ratio``; with the lanes kernel also ``mvs.lanes``, ``mvs.lanes_wind``,
``mvs.numba_wind`` (all N), ``montecarlo_lanes_s`` and ``ratios`` (lanes / numba, per N).
``sweep_pairs_per_s`` ``{"numba", "lanes"}``: the Monte Carlo read as ``mission sweep``
throughput, cell x scene pairs per second (one pair is one five-aircraft 120 s scenario through
``simulate_many``, as mission/sweep/evaluate.py flies them; summaries included).
"""

import argparse
import math
import statistics
import time

from _report import add_common_args, check_target, write_report

from mission.plan import build_plan
from mission.sim.montecarlo import random_plans
from mission.sim.numba_engine import integrate_numba
from mission.sim.numpy_engine import integrate_numpy
from mission.sim.problem import problem_from_plans
from mission.sim.run import simulate_many
from mission.sim.wind_scenes import with_wind

try:  # an older tree has no lanes kernel: the bench still runs there, with today's names
    from mission.sim.lanes_engine import integrate_lanes
except ImportError:
    integrate_lanes = None


def python_loop(p, n_steps, dt):
    """The same model, written the obvious way: a Python loop per vehicle per RK4 stage."""
    from mission.guidance.leader import CC_MAX_DETOUR  # noqa: F401  (same law; constants only)

    n = p.n
    x, y, g = list(p.x0), list(p.y0), list(p.gamma0)
    phase = [0.0] * n
    sp, lo, hi, c1, c2 = list(p.speed), list(p.u_min), list(p.u_max), list(p.c1), list(p.c2)
    nb, lead = list(p.neighbour), list(p.is_leader)
    tx, ty, rad, dirn = list(p.target_x), list(p.target_y), list(p.orbit_radius), list(p.orbit_direction)

    def wrap(a):
        return a - 2 * math.pi * math.floor((a + math.pi) / (2 * math.pi))

    def demand(i, xs, ys, gs):
        if lead[i]:
            dx, dy = xs[i] - tx[i], ys[i] - ty[i]
            if phase[i] >= 0.5:
                r, phi = math.hypot(dx, dy), math.atan2(dy, dx)
                w = dirn[i] * sp[i] / rad[i]
                chi = phi + dirn[i] * (math.pi / 2 + math.atan((r - rad[i]) / rad[i]))
                return w + 2.0 * abs(w) * wrap(chi - gs[i])
            dn = -dx * math.sin(gs[i]) + dy * math.cos(gs[i])
            den = rad[i] ** 2 - (dx * dx + dy * dy)
            den = math.copysign(max(abs(den), 1e-9 * rad[i] ** 2), den)
            return sp[i] * 2 * (dn + dirn[i] * rad[i]) / den
        j = nb[i]
        los = math.atan2(ys[j] - ys[i], xs[j] - xs[i])
        return c1[i] * wrap(gs[j] - gs[i]) + c2[i] * math.sin(wrap(los - gs[i]))

    def rates(xs, ys, gs):
        out = []
        for i in range(n):
            u = min(max(demand(i, xs, ys, gs), lo[i]), hi[i])
            out.append((sp[i] * math.cos(gs[i]), sp[i] * math.sin(gs[i]), u))
        return out

    for _ in range(n_steps):
        for i in range(n):  # phase update (simplified: join -> hold only), once per step
            if lead[i] and phase[i] < 0.5:
                r = math.hypot(x[i] - tx[i], y[i] - ty[i])
                if abs(r - rad[i]) < 0.05 * rad[i]:
                    phase[i] = 1.0
        k1 = rates(x, y, g)
        k2 = rates(*[[s[i] + 0.5 * dt * k1[i][c] for i in range(n)] for c, s in enumerate((x, y, g))])
        k3 = rates(*[[s[i] + 0.5 * dt * k2[i][c] for i in range(n)] for c, s in enumerate((x, y, g))])
        k4 = rates(*[[s[i] + dt * k3[i][c] for i in range(n)] for c, s in enumerate((x, y, g))])
        x, y, g = (
            [s[i] + dt / 6 * (k1[i][c] + 2 * k2[i][c] + 2 * k3[i][c] + k4[i][c]) for i in range(n)]
            for c, s in enumerate((x, y, g))
        )
    return x, y, g


def rate(fn, n_vehicles, n_steps, reps):
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return n_vehicles * n_steps / statistics.median(times)


def side_by_side(fns, n_vehicles, n_steps, reps):
    """Vehicle-steps/s of each of ``fns``, timed in alternation (a load spike hits all alike)."""
    times = [[] for _ in fns]
    for _ in range(reps):
        for fn, out in zip(fns, times):
            t0 = time.perf_counter()
            fn()
            out.append(time.perf_counter() - t0)
    return [n_vehicles * n_steps / statistics.median(t) for t in times]


def windy_problem(plans):
    """The plans in a steady 6 m/s wind from 45 k deg, light turbulence, ground mode."""
    scenes = [build_plan(with_wind(p.scenario, 6.0, 45.0 * k, "light", seed=k + 1)) for k, p in enumerate(plans)]
    return problem_from_plans(scenes)


def wind_and_lanes(mvs, args, scale, dt):
    """``mvs.numba_wind`` (and the lanes kernel's figures, side by side) for each N."""
    engines = [("numba", integrate_numba)] + ([("lanes", integrate_lanes)] if integrate_lanes else [])
    print(f"{'N':>6} " + " ".join(f"{name + ' ' + air:>16}" for air in ("still", "wind") for name, _ in engines))
    ratios = {}
    for n in (10, 1000, 10000):
        plans = random_plans(max(1, n // 10), 10, seed=n)
        still, windy = problem_from_plans(plans), windy_problem(plans)
        steps = max(50, int(scale * 20_000_000 // n)) if n > 10 else int(scale * 12000)
        row = []
        for key, p, st in (("", still, steps), ("_wind", windy, max(20, steps // 2))):
            figs = side_by_side([lambda f=f, p=p: f(p, st * dt, dt) for _, f in engines], n, st, args.reps)
            for (name, _), r in zip(engines, figs):
                if name != "numba" or key:
                    mvs.setdefault(name + key, {})[str(n)] = r / 1e6
                row.append(r / 1e6)
            if len(figs) > 1:
                ratios[f"{n}{key or '_still'}"] = figs[1] / figs[0]
        print(f"{n:>6} " + " ".join(f"{r:>16.2f}" for r in row))
    for key, r in ratios.items():
        print(f"  lanes / numba at N = {key}: {r:.2f}x")
    return ratios


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    add_common_args(ap)
    args = ap.parse_args()
    check_target(args.json)
    mvs = {"numba": {}, "numpy": {}, "python": {}}
    dt = 0.01
    scale = 0.1 if args.quick else 1.0
    # warm the numba cache / JIT so compile time is not measured
    integrate_numba(problem_from_plans(random_plans(1, 5)), 0.05, dt)

    print(
        f"{'N':>6} {'numba Mvs/s':>12} {'numpy Mvs/s':>12} {'python Mvs/s':>13} {'numba/numpy':>12} {'numba/python':>13}"
    )
    for n in (10, 1000, 10000):
        plans = random_plans(max(1, n // 10), 10, seed=n)
        p = problem_from_plans(plans)
        steps_fast = max(50, int(scale * 20_000_000 // n)) if n > 10 else int(scale * 12000)
        steps_np = max(20, int(scale * 2_000_000 // n)) if n > 10 else int(scale * 2000)
        steps_py = max(2, int(scale * 100_000 // n))
        r_nb = rate(lambda: integrate_numba(p, steps_fast * dt, dt), n, steps_fast, args.reps)
        r_np = rate(lambda: integrate_numpy(p, steps_np * dt, dt), n, steps_np, max(1, args.reps // 2))
        r_py = rate(lambda: python_loop(p, steps_py, dt), n, steps_py, max(1, args.reps // 2))
        for engine, r in (("numba", r_nb), ("numpy", r_np), ("python", r_py)):
            mvs[engine][str(n)] = r / 1e6
        print(
            f"{n:>6} {r_nb / 1e6:>12.2f} {r_np / 1e6:>12.3f} {r_py / 1e6:>13.4f} {r_nb / r_np:>12.1f} {r_nb / r_py:>13.0f}"
        )

    if integrate_lanes:
        integrate_lanes(problem_from_plans(random_plans(1, 5)), 0.05, dt)
    ratios = wind_and_lanes(mvs, args, scale, dt)

    n_sc = 1000 if not args.quick else 100
    plans = random_plans(n_sc, 5, seed=42)
    t0 = time.perf_counter()
    summaries = simulate_many(plans, 120.0, dt, engine="numba")
    mc_s = time.perf_counter() - t0
    mc_lanes = None
    if integrate_lanes:
        t0 = time.perf_counter()
        simulate_many(plans, 120.0, dt, engine="lanes")
        mc_lanes = time.perf_counter() - t0
        print(f"Monte Carlo through the lanes kernel: {mc_lanes:.2f} s wall ({mc_s / mc_lanes:.2f}x faster)")
    pairs = {"numba": n_sc / mc_s, **({"lanes": n_sc / mc_lanes} if mc_lanes else {})}
    print("sweep throughput (cell x scene pairs/s): " + ", ".join(f"{k} {v:.0f}" for k, v in pairs.items()))
    conv = sum(s["converged"] for s in summaries)
    p = problem_from_plans(plans[:20])
    py_rate = rate(lambda: python_loop(p, 20, dt), p.n, 20, 1)
    vs = n_sc * 5 * 12000
    print(
        f"Monte Carlo: {n_sc} x 5-aircraft scenarios x 120 s (dt {dt}): {mc_s:.2f} s wall "
        f"({vs / mc_s / 1e6:.1f} M vehicle-steps/s, incl. summaries), {conv}/{n_sc} converged; "
        f"python loop would take ~{vs / py_rate:.0f} s (ratio {vs / py_rate / mc_s:.0f}x)"
    )
    write_report(
        args.json,
        "bench_sim",
        {
            "mvs": mvs,
            "montecarlo_s": mc_s,
            "montecarlo_scenarios": n_sc,
            "montecarlo_converged": conv,
            "montecarlo_python_ratio": vs / py_rate / mc_s,
            "sweep_pairs_per_s": pairs,
            **({"montecarlo_lanes_s": mc_lanes, "ratios": ratios} if mc_lanes else {}),
        },
        args.quick,
    )


if __name__ == "__main__":
    main()
