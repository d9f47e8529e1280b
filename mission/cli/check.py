"""`mission check`: pre-flight findings, one line each; exit 1 if any fails."""

from mission.check import run_checks
from mission.cli._common import check_output_file, write_json
from mission.plan import build_plan
from mission.scenario import load_scenario


def add_parser(sub) -> None:
    p = sub.add_parser(
        "check",
        help="pre-flight: graph, Assumption 1, orbit feasibility, saturation, gain stability",
        description="Check a scenario before flight: the communication graph and Assumption 1, "
        "each leader's CC arc and orbit rates against its limits, Theorem 3 (u_min < omega_root < "
        "u_max) for every follower, the local stability of every follower edge under the chosen "
        "gains (linearised with the follower-neighbour range, which the paper's proof drops), and "
        "gains that make every edge stable. Exit 0 if all pass, 1 if any fails.",
    )
    p.add_argument("scenario", help="scenario TOML file")
    p.add_argument("--json", metavar="PATH|-", help="write the findings as JSON to PATH, or stdout with '-'")
    p.set_defaults(func=run)


def run(args) -> int:
    scenario = load_scenario(args.scenario)
    check_output_file(args.json)
    plan = build_plan(scenario)
    findings = run_checks(plan)
    failed = any(f.status == "fail" for f in findings)
    if args.json:
        write_json(
            {
                "scenario": scenario.name,
                "ok": not failed,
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
        print(f"{scenario.name}: {'FAILED' if failed else 'all checks passed'}")
    return 1 if failed else 0
