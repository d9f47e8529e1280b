"""Circumnavigation in wind, both laws side by side (not a test). See docs/guides/wind.md.

1. The wind study's chain (leader on an exact 200 m ground circle at 20 m/s, followers at
   22/18/25 m/s, certified gains): ground distance / expected radius over t >= 900 s for the
   paper's law on air data, today's law (course in, u as a heading rate = ``wind_mode = "air"``)
   and course-rate without a ground-speed hold (mission.sim.wind_chain); then the same chain
   through the batch kernel with a real leader in both modes, and the leader's orbit-hold error.
2. The realistic 5-aircraft scenario (config/realistic.toml) at w/V 0.1, 0.2, 0.3 (V: the
   leader's 25 m/s) from 8 directions, both modes, steady and light / moderate turbulence
   (20 seeds each), airspeed ranges 0.6..1.4 x speed: the worst ground-distance band (|d/r - 1|
   over the last two laps), the worst per-vehicle RMS of it, and the fractions that encircle and
   converge (lap-mean within 1 / 5 / 10 %); and the same worst over the scenes `mission check`
   accepts (its `wind` lines per scene, the gust margin included: a scene with a FAIL is refused).
3. Kernel throughput: vehicle-steps/s in still air, steady wind and moderate turbulence.

    python bench/bench_wind.py [--only chain|scenes|throughput] [--airspeed-scale LO HI]
                               [--ratio R ...] [--level L ...] [--mode M ...] [--quick] [--json PATH]

``--ratio`` / ``--level`` / ``--mode`` run the scenes of those w/V ratios (0.1 0.2 0.3), turbulence
levels (none light moderate) and modes (ground air) only (default all; a cheap subset to iterate on,
e.g. ``--only scenes --ratio 0.3 --level moderate --mode ground``, ~8 s).

``--json`` figures: ``chain`` {law: {ratio: [[min, max] | null per follower]}}, ``chain_kernel``
{mode: {ratio: [[min, max]...]}}, ``leader_hold_m`` {mode: {ratio: half-width m}}, ``scenes``
{mode: {ratio: {level: {worst, worst_in_range, worst_accepted, accepted, at_range, rms, rms_worst,
encircle, converged, runs}}}} (``accepted``: the fraction of scenes; ``worst_accepted`` null when
none is), ``scenes_worst`` {mode: {all, accepted}}, ``mvs`` {case: M/s}.
"""

import argparse
import time
from pathlib import Path

import numpy as np
from _report import add_common_args, check_target, write_report

from mission.check.finding import FAIL
from mission.check.wind import wind_checks
from mission.plan import build_plan
from mission.scenario import load_scenario, scenario_from_dict
from mission.sim.montecarlo import random_plans
from mission.sim.numba_engine import integrate_numba
from mission.sim.problem import problem_from_plans
from mission.sim.summary import wind_statistics
from mission.sim.wind_chain import LAWS, chain_band
from mission.sim.wind_scenes import with_wind

CONFIG = Path(__file__).resolve().parent.parent / "config"
RATIOS = (0.1, 0.2, 0.3)
DIRECTIONS = tuple(45.0 * k for k in range(8))
LEVELS = ("none", "light", "moderate")
AT_RANGE_MPS = 0.25  # within this of a bound of its airspeed range, a vehicle-run counts as "at range"


def chain_scenario():
    vehicles = [{"id": 1, "role": "leader", "position": [200.0, 0.0], "gamma": float(np.pi / 2), "speed": 20.0,
                 "orbit_radius": 200.0, "orbit_direction": "ccw"}]  # fmt: skip
    for vid, speed, pos in ((2, 22.0, [0.0, 240.0]), (3, 18.0, [-190.0, 0.0]), (4, 25.0, [0.0, -260.0])):
        vehicles.append({"id": vid, "role": "follower", "position": pos, "gamma": 3.14, "speed": speed,
                         "out_neighbour": vid - 1})  # fmt: skip
    raw = {"schema": 1, "world": {"target": [0.0, 0.0], "origin": {"lat": 47.0, "lon": 8.0}},
           "defaults": {"bank_limits_deg": [35.0, 35.0]}, "vehicle": vehicles}  # fmt: skip
    return scenario_from_dict(raw, source="<wind chain>")


def _band(result, i):
    st = wind_statistics(result, i)
    r = result.wind_window.radius[i]
    return [st["d_min"] / r, st["d_max"] / r], st


def chain_figures(quick):
    sc = chain_scenario()
    plan = build_plan(sc)
    t0 = time.perf_counter()
    study = chain_band(RATIOS, gains=(plan.c1, plan.c2), duration_s=600.0 if quick else 1200.0,
                       settle_s=450.0 if quick else 900.0, dt_s=0.05)  # fmt: skip
    print(f"1. chain, leader on an exact ground circle (gains {plan.c1}/{plan.c2}; {time.perf_counter() - t0:.0f} s)")
    print(f"{'law':>14} {'w/V':>4}  ground distance / expected radius, followers 2 3 4 (t >= settle)")
    chain = {law: {} for law in LAWS}
    for (law, ratio), bands in study.items():
        chain[law][str(ratio)] = bands
        text = "  ".join("stops circling" if b is None else f"{b[0]:.2f}-{b[1]:.2f}" for b in bands)
        print(f"{law:>14} {ratio:>4}  {text}")
    plans = [build_plan(with_wind(sc, r * 20.0, 225.0, mode=m, airspeed_scale=(0.6, 1.4)))
             for m in ("ground", "air") for r in RATIOS]  # fmt: skip
    res = integrate_numba(problem_from_plans(plans), 600.0 if quick else 1200.0, 0.02)
    kernel, hold = {"ground": {}, "air": {}}, {"ground": {}, "air": {}}
    print("   the same chain through the kernel with the real leader (its orbit hold)")
    for q, (m, r) in enumerate((m, r) for m in ("ground", "air") for r in RATIOS):
        bands = [_band(res, 4 * q + i) for i in range(4)]
        kernel[m][str(r)] = [b for b, _ in bands[1:]]
        hold[m][str(r)] = 0.5 * (bands[0][1]["d_max"] - bands[0][1]["d_min"])
        text = "  ".join(f"{b[0]:.3f}-{b[1]:.3f}" + ("" if st["winding"] >= 0.9 * st["laps"] else " (stops)")
                         for b, st in bands[1:])  # fmt: skip
        print(f"{m:>14} {r:>4}  {text}   leader +-{hold[m][str(r)]:.1f} m")
    return chain, kernel, hold


def scene_figures(quick, airspeed_scale=(0.6, 1.4), ratios=RATIOS, levels=LEVELS, modes=("ground", "air")):
    import dataclasses

    base = load_scenario(CONFIG / "realistic.toml")
    # The certified gains once (a search of ~0.5 s), not once per scene: they do not depend on the wind.
    nominal = build_plan(base)
    base = dataclasses.replace(base, guidance=dataclasses.replace(base.guidance, c1=nominal.c1, c2=nominal.c2))
    seeds = 2 if quick else 20
    dirs = DIRECTIONS[::4] if quick else DIRECTIONS
    duration = 600.0
    keys, plans, accepted = [], [], []
    for mode in modes:
        for ratio in ratios:
            for level in levels:
                for seed in range(1 if level == "none" else seeds):
                    for d in dirs:
                        sc = with_wind(base, ratio * 25.0, d, level, seed + 1, mode, airspeed_scale=airspeed_scale)
                        keys.append((mode, ratio, level))
                        plans.append(build_plan(sc))
                        accepted.append(not any(f.status == FAIL for f in wind_checks(plans[-1])))
    t0 = time.perf_counter()
    prob = problem_from_plans(plans)
    res = integrate_numba(prob, duration, 0.05)
    wall = time.perf_counter() - t0
    n = len(base.vehicles)
    out = {}
    band = {"none": 0.01, "light": 0.05, "moderate": 0.10}
    for q, key in enumerate(keys):
        cell = out.setdefault(key, {"worst": 0.0, "worst_in_range": 0.0, "at_range": 0, "rms_worst": 0.0, "e2": 0.0,
                                    "encircle": 0, "converged": 0, "runs": 0, "worst_accepted": None,
                                    "scenes": 0, "accepted": 0})  # fmt: skip
        cell["scenes"] += 1
        cell["accepted"] += int(accepted[q])
        for i in range(q * n, (q + 1) * n):
            st = wind_statistics(res, i)
            r = res.wind_window.radius[i]
            dev = max(abs(st["d_min"] / r - 1), abs(st["d_max"] / r - 1))
            cell["worst"] = max(cell["worst"], dev)
            if accepted[q]:
                cell["worst_accepted"] = max(cell["worst_accepted"] or 0.0, dev)
            # The hold approaches a bound of the airspeed range (time constant 1 s), never crosses it.
            at_range = (
                st["va_max"] > prob.wind.va_max[i] - AT_RANGE_MPS or st["va_min"] < prob.wind.va_min[i] + AT_RANGE_MPS
            )
            cell["at_range"] += int(at_range)
            cell["worst_in_range"] = cell["worst_in_range"] if at_range else max(cell["worst_in_range"], dev)
            cell["rms_worst"] = max(cell["rms_worst"], st["rms"])
            cell["e2"] += st["rms"] ** 2
            enc = st["winding"] >= 0.9 * st["laps"]
            cell["encircle"] += int(enc)
            cell["converged"] += int(enc and st["lap_dev"] <= band[key[2]] and st["rate_dev"] <= band[key[2]])
            cell["runs"] += 1
    print(f"\n2. realistic 5 aircraft, {len(dirs)} directions, {seeds} seeds, airspeed ranges {airspeed_scale[0]}-"
          f"{airspeed_scale[1]} x speed: {len(plans)} scenarios x {duration:.0f} s in {wall:.0f} s")  # fmt: skip
    print("   worst: max |d/r - 1| over every vehicle and run; rms: over all of them, rms max: the worst vehicle's")
    print("   in range: the worst of the vehicle-runs whose airspeed kept off its range's bounds in the window; "
          "at range: the fraction that did not")  # fmt: skip
    print("   accepted: the fraction of scenes `mission check` accepts (wind lines), accepted worst: theirs")
    cols = f"{'in range':>8} {'at range':>8} {'accepted':>8} {'acc worst':>9} {'rms':>6} {'rms max':>7} {'encircle':>8} {'conv':>6}"
    heads = {"ground": f"{'ground: worst':>13} {cols}", "air": f"{'air: worst':>10} {cols}"}
    print(f"{'w/V':>4} {'turbulence':>10} | " + " | ".join(heads[m] for m in modes))
    table = {m: {} for m in modes}
    for ratio in ratios:
        for level in levels:
            row = []
            for mode in modes:
                c = out[(mode, ratio, level)]
                fig = {"worst": c["worst"], "worst_in_range": c["worst_in_range"], "at_range": c["at_range"] / c["runs"],
                       "rms_worst": c["rms_worst"], "rms": (c["e2"] / c["runs"]) ** 0.5, "encircle": c["encircle"] / c["runs"],
                       "converged": c["converged"] / c["runs"], "runs": c["runs"],
                       "worst_accepted": c["worst_accepted"], "accepted": c["accepted"] / c["scenes"]}  # fmt: skip
                table[mode].setdefault(str(ratio), {})[level] = fig
                acc = "-" if fig["worst_accepted"] is None else f"{fig['worst_accepted']:.2%}"
                row.append(f"{fig['worst']:>{13 if mode == 'ground' else 10}.2%} {fig['worst_in_range']:>8.2%} "
                           f"{fig['at_range']:>8.1%} {fig['accepted']:>8.0%} {acc:>9} {fig['rms']:>6.2%} {fig['rms_worst']:>7.2%} "
                           f"{fig['encircle']:>8.0%} {fig['converged']:>6.0%}")  # fmt: skip
            print(f"{ratio:>4} {level:>10} | " + " | ".join(row))
    worst = {}
    for mode in modes:
        cells = [c for k, c in out.items() if k[0] == mode]
        acc = [c["worst_accepted"] for c in cells if c["worst_accepted"] is not None]
        worst[mode] = {"all": max(c["worst"] for c in cells), "accepted": max(acc) if acc else None}
        text = "none accepted" if not acc else f"{max(acc):.2%}"
        print(f"   {mode}: worst band over every scene {worst[mode]['all']:.2%}, over the accepted ones {text}")
    return table, worst


def throughput(quick):
    # 60 s runs: the settle window (the statistics) is their last 10%, as in a real run.
    plans = random_plans(40 if quick else 200, 5, seed=9)
    cases = {"still air": plans, "steady wind": [build_plan(with_wind(p.scenario, 6.0, 250.0)) for p in plans],
             "moderate turbulence": [build_plan(with_wind(p.scenario, 6.0, 250.0, "moderate")) for p in plans]}  # fmt: skip
    steps = 1000 if quick else 6000
    probs = {name: problem_from_plans(ps) for name, ps in cases.items()}
    for prob in probs.values():
        integrate_numba(prob, 0.05, 0.01)  # compile / warm
    best = {name: float("inf") for name in cases}
    for _ in range(2 if quick else 3):  # interleaved: the machine is shared, its load drifts between cases
        for name, prob in probs.items():
            t0 = time.perf_counter()
            integrate_numba(prob, steps * 0.01, 0.01)
            best[name] = min(best[name], time.perf_counter() - t0)
    mvs = {name: probs[name].n * steps / best[name] / 1e6 for name in cases}
    base = mvs["still air"]
    print(
        "\n3. kernel throughput (best of 3, interleaved): "
        + ", ".join(f"{k} {v:.1f} M/s ({v / base:.2f}x)" for k, v in mvs.items())
    )
    return mvs


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=("chain", "scenes", "throughput"), help="run one part")
    ap.add_argument("--airspeed-scale", nargs=2, type=float, default=(0.6, 1.4), metavar=("LO", "HI"),
                    help="scenes: every vehicle's airspeed range as LO..HI x its speed (default 0.6 1.4)")  # fmt: skip
    ap.add_argument("--ratio", nargs="+", type=float, choices=RATIOS, default=RATIOS, help="scenes: w/V ratios to run")
    ap.add_argument("--level", nargs="+", choices=LEVELS, default=LEVELS, help="scenes: turbulence levels to run")
    ap.add_argument("--mode", nargs="+", choices=("ground", "air"), default=("ground", "air"),
                    help="scenes: wind modes to run")  # fmt: skip
    add_common_args(ap)
    args = ap.parse_args()
    check_target(args.json)
    figures = {}
    if args.only in (None, "chain"):
        figures["chain"], figures["chain_kernel"], figures["leader_hold_m"] = chain_figures(args.quick)
    if args.only in (None, "scenes"):
        if not 0.0 < args.airspeed_scale[0] <= 1.0 <= args.airspeed_scale[1]:
            ap.error(f"--airspeed-scale: need 0 < LO <= 1 <= HI, got {args.airspeed_scale[0]} {args.airspeed_scale[1]}")
        figures["scenes"], figures["scenes_worst"] = scene_figures(
            args.quick, tuple(args.airspeed_scale), tuple(args.ratio), tuple(args.level), tuple(args.mode)
        )
    if args.only in (None, "throughput"):
        figures["mvs"] = throughput(args.quick)
    write_report(args.json, "bench_wind", figures, args.quick)


if __name__ == "__main__":
    main()
