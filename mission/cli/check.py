"""`mission check`: the theory and each leader's flown law for a scenario, one line each; exit 1 if any fails."""

import dataclasses
import time
from pathlib import Path

from mission.check import certify, failed
from mission.check.tuned import tune_findings
from mission.cli._common import check_output_file, run_length, write_json
from mission.errors import MissionError
from mission.plan import build_plan
from mission.plan.design import design_plan
from mission.plan.roll_lag import BACKENDS
from mission.plan.write_back import with_gains
from mission.scenario import load_scenario
from mission.scenario.loader import scenario_from_toml

GRAPH_RULES = ("nearest", "nearest-connected", "fastest-certified")


def add_parser(sub) -> None:
    p = sub.add_parser(
        "check",
        help="before flight: graph, Assumption 1, leader orbits, Theorem 3, gain stability, and the plan flown",
        description="Check a scenario before flight: the communication graph and Assumption 1; each "
        "leader's CC arc and orbit rates against its limits; Theorem 3 (u_min < omega_root < u_max) for every "
        "follower; the local stability of every follower edge under the chosen gains (linearised with the "
        "follower-neighbour range, which the paper's proof drops); gains that make every edge stable; and, "
        "because those certificates are local, the plan flown from its start through the batch kernel of "
        "`mission sim`, each aircraft judged by the same rule (within 1% of its expected radius and rate "
        "over the last 10% of the run). A leader whose CC arc does not fit but whose vector-field approach "
        "brings it onto its orbit is INFO, not a failure. What this passes converges in `mission sim` over "
        "the same run; what it fails on graph, leader, saturation, stability or flight does not (fence, "
        "separation and airframe failures are about safety). Exit 0 if all pass, 1 if any fails, 2 on bad input.",
    )
    p.add_argument("scenario", help="scenario TOML file")
    p.add_argument(
        "--duration", type=float, help="the run the aircraft must converge within, s (default: [sim] duration)"
    )
    p.add_argument("--dt", type=float, help="integration step of the flight, s (default: [sim] dt)")
    p.add_argument("--json", metavar="PATH|-", help="write the findings as JSON to PATH, or stdout with '-'")
    p.add_argument(
        "--airframe",
        choices=BACKENDS,
        default="mock",
        help="whose roll response the edge certificate includes (default: mock)",
    )
    p.add_argument(
        "--graph",
        choices=GRAPH_RULES,
        help="check (and tune) under this graph rule instead of the scenario's [guidance] graph",
    )
    p.add_argument(
        "--tune",
        action="store_true",
        help="design each follower's gains for the largest certified decay within the margins, then check those",
    )
    p.add_argument(
        "--refine",
        action="store_true",
        help="with --tune: among each follower's certified pairs, fly the candidates through the batch kernel "
        "(one graph level at a time) and keep the one that settles soonest",
    )
    p.add_argument("--write", metavar="PATH", help="with --tune: write the scenario with the designed gains to PATH")
    p.set_defaults(func=run)


def run(args) -> int:
    scenario = load_scenario(args.scenario)
    duration, dt = run_length(scenario, args.duration, args.dt)
    check_output_file(args.json)
    if (args.write or args.refine) and not args.tune:
        raise MissionError("--write and --refine need --tune (they act on the designed gains)")
    check_output_file(args.write, "--write")
    if args.graph:
        scenario = dataclasses.replace(scenario, guidance=dataclasses.replace(scenario.guidance, graph=args.graph))
    plan = build_plan(scenario)
    design = None
    if args.tune:
        t0 = time.perf_counter()
        design = design_plan(plan, args.airframe)
        took = time.perf_counter() - t0
        if args.refine:
            from mission.check.refine import refine_by_flight

            design = refine_by_flight(design, args.airframe, duration, dt)
        plan = design.plan
    findings = certify(plan, duration, dt, args.airframe)
    if design is not None:
        findings += tune_findings(design, findings, took, args.airframe)
    bad = failed(findings)
    if args.write:
        _write(args, plan)
    if args.json:
        write_json(
            {
                "scenario": scenario.name,
                "ok": not bad,
                "gains": plan.gains_summary(),
                "findings": [
                    {
                        "status": f.status,
                        "check": f.check,
                        "vehicle": f.vehicle,
                        "message": f.message,
                        **({"data": f.data} if f.data else {}),
                    }
                    for f in findings
                ],
            },
            args.json,
        )
    if args.json != "-":
        for f in findings:
            print(f.line())
        print(f"{scenario.name}: {'FAILED' if bad else 'all checks passed'}")
    return 1 if bad else 0


def _write(args, plan) -> None:
    """The scenario file with each designed follower's gains (and --graph), loaded again first."""
    gains = {vid: (c1, c2) for vid, c1, c2, src in plan.vehicle_gains if src == "designed"}
    text = with_gains(Path(args.scenario).read_text(encoding="utf-8"), gains, args.graph)
    scenario_from_toml(text, source=args.write)  # what we write must load
    Path(args.write).write_text(text, encoding="utf-8")
    print(f"wrote {args.write}: designed gains for followers {', '.join(map(str, sorted(gains))) or 'none'}")
