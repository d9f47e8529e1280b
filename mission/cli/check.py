"""`mission check`: the theory and each leader's flown law for a scenario, one line each; exit 1 if any fails."""

from mission.check import certify, failed
from mission.cli._common import check_output_file, run_length, write_json
from mission.plan import build_plan
from mission.scenario import load_scenario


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
    p.set_defaults(func=run)


def run(args) -> int:
    scenario = load_scenario(args.scenario)
    duration, dt = run_length(scenario, args.duration, args.dt)
    check_output_file(args.json)
    plan = build_plan(scenario)
    findings = certify(plan, duration, dt)
    bad = failed(findings)
    if args.json:
        write_json(
            {
                "scenario": scenario.name,
                "ok": not bad,
                "gains": {"c1": plan.c1, "c2": plan.c2, "source": plan.gains_source},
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
