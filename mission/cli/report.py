"""`mission report`: the summary JSON and the figures of a flight, from its logs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "report",
        help="summary and figures from flight logs gathered from hosts",
        description="Read every agent-N-K.jsonl in the LOGDIRs (one per host, or one swarm's log directory), "
        "compute the summary JSON that `mission swarm` prints (convergence, min_separation_m, per-aircraft "
        "ticks_missing and bus drop counters, logs_complete) and write the figures. Incomplete logs (missing "
        "ticks, torn lines, an agent killed) are flagged and each gap is said on stderr.",
    )
    parser.add_argument("log_dirs", nargs="+", type=Path, metavar="LOGDIR", help="directories holding flight logs")
    parser.add_argument("--json", metavar="PATH|-", help="write the summary JSON to PATH ('-': stdout; default stdout)")
    parser.add_argument("--plot", metavar="DIR", help="write the paper's figures (PNG) into DIR")
    parser.add_argument("--scenario", type=Path, metavar="FILE", help="scenario file (default: the one the logs carry)")
    parser.add_argument("--swarm", help="which run, when the directories hold logs of several (swarm name)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mission.cli._common import check_output_file, prepare_output_dir, write_json
    from mission.report import report

    check_output_file(args.json)
    prepare_output_dir(args.plot)
    rep = report(args.log_dirs, args.scenario, args.swarm)
    for v in rep.summary["vehicles"]:
        for issue in v.get("log_issues", []):
            print(f"mission report: aircraft {v['id']}: {issue}", file=sys.stderr)
    if not rep.summary["logs_complete"]:
        print("mission report: logs incomplete (see above); the summary covers what was logged", file=sys.stderr)
    write_json(rep.summary, args.json or "-")
    if args.plot:
        from mission.analysis.plots import write_figures
        from mission.report.summary import common_airspeed, common_traces

        t, x, y, u = common_traces(rep.flown_plan, rep.tracks, rep.time_scale)
        speeds = common_airspeed(rep.flown_plan, rep.tracks)
        paths = write_figures(rep.flown_plan, t, x, y, u, args.plot, " (flight logs)", rep.summary, speeds)
        print(f"figures: {', '.join(str(p) for p in paths)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    from mission.cli import run_one

    sys.exit(run_one("report"))
