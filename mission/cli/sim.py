"""`mission sim`: batch (pure maths) simulation of a scenario, summary JSON and figures."""

import sys

from mission.cli._common import (
    Progress,
    announce_gains,
    check_output_file,
    prepare_output_dir,
    result_line,
    run_length,
    write_json,
)
from mission.plan import build_plan, require_flyable
from mission.scenario import load_scenario
from mission.sim.run import DEFAULT_ENGINE, ENGINES, simulate


def add_parser(sub) -> None:
    p = sub.add_parser(
        "sim",
        help="batch (pure maths) simulation of a scenario",
        description="Integrate the closed loop (RK4, guidance evaluated at every stage) for one "
        "scenario and report, per vehicle, the final radius and turn rate against the expected "
        "v_i/|omega_root| and omega_root, and whether it converged (within 1% of both over the last 10% of the run). Prints one line on "
        "stderr saying whether every aircraft converged. Exit 0 if all converged, 1 if any did not, 2 on "
        "bad input.",
    )
    p.add_argument("scenario", help="scenario TOML file (see config/)")
    p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's [sim] duration)")
    p.add_argument("--dt", type=float, help="integration step, s (default: the scenario's [sim] dt)")
    p.add_argument("--json", metavar="PATH|-", help="write the summary JSON to PATH, or stdout with '-'")
    p.add_argument("--plot", metavar="DIR", help="write the paper's figures (PNG) into DIR")
    p.add_argument(
        "--engine",
        choices=list(ENGINES),
        default=DEFAULT_ENGINE,
        help=f"integrator: SIMD-lanes kernel, fused numba kernel or the numpy reference (default {DEFAULT_ENGINE})",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    scenario = load_scenario(args.scenario)
    duration, dt = run_length(scenario, args.duration, args.dt)
    check_output_file(args.json)
    prepare_output_dir(args.plot)
    plan = build_plan(scenario)
    require_flyable(plan)
    announce_gains(plan, "sim")
    progress = Progress(f"sim {scenario.name}")
    summary, result = simulate(plan, duration, dt, engine=args.engine, traces=bool(args.plot), progress=progress)
    progress.done()
    if args.json:
        write_json(summary, args.json)
    if args.json != "-":
        print(_table(summary))
    if args.plot:
        from mission.analysis.plots import write_figures

        paths = write_figures(
            plan, result.trace_t, result.trace_x, result.trace_y, result.trace_u, args.plot, summary=summary,
            airspeed=result.trace_airspeed,
        )  # fmt: skip
        print(f"figures: {', '.join(str(p) for p in paths)}", file=sys.stderr)
    print(result_line(summary), file=sys.stderr)
    return 0 if summary["converged"] else 1


def _table(summary) -> str:
    rows = [
        f"{summary['scenario']} ({summary['backend']}, {summary['duration']} s): "
        f"converged = {str(summary['converged']).lower()}",
        f"{'id':>3} {'role':8} {'out':>4} {'root':>4} {'radius':>9} {'expected':>9} "
        f"{'rate':>8} {'expected':>8} {'conv':>5} {'t_conv':>7} {'sat_s':>6}",
    ]
    for v in summary["vehicles"]:

        def f(x, spec):
            return format(x, spec) if x is not None else "-"

        rows.append(
            f"{v['id']:>3} {v['role']:8} {f(v['out_neighbour'], '>4')} {f(v['root_leader'], '>4')} "
            f"{f(v['radius_final'], '9.3f')} {f(v['radius_expected'], '9.3f')} "
            f"{f(v['turn_rate_final'], '8.4f')} {f(v['turn_rate_expected'], '8.4f')} "
            f"{'yes' if v['converged'] else 'NO':>5} {f(v['t_converged'], '7.2f')} {f(v['saturated_s'], '6.2f')}"
        )
    return "\n".join(rows)
