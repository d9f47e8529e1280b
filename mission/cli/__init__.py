"""`mission` console script: one sub-command per module in this package.

Each sub-command module exposes ``add_parser(subparsers)`` (registers its arguments and sets
``func``). Errors of the ``MissionError`` family become one line on stderr and exit code 2
(user input) or 1 (a check that failed, a run that did not converge); no tracebacks for user mistakes.
"""

import argparse
import importlib
import importlib.metadata
import sys

from mission.errors import MissionError

# Module names under mission.cli, in the order `mission --help` lists them.
SUBCOMMANDS = [
    "sim",
    "check",
    "bus",
    "vehicle",
    "start",
    "preflight",
    "swarm",
    "monitor",
    "report",
    "keys",
    "sweep",
    "aircraft",
]


def package_version() -> str:
    """The installed distribution's version (pyproject.toml), or say plainly that it is not installed."""
    try:
        return importlib.metadata.version("circumnav")
    except importlib.metadata.PackageNotFoundError:
        return "(not installed: run `pip install -e .`)"


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mission",
        description="circumnav: bearing-only distributed circumnavigation of a target by "
        "fixed-wing aircraft with asymmetric turn limits (MAVLink + zenoh).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in SUBCOMMANDS if only is None else [only]:
        importlib.import_module(f"mission.cli.{name}").add_parser(sub)
    return parser


def main(argv: list[str] | None = None, only: str | None = None) -> int:
    args = build_parser(only).parse_args(argv)
    try:
        code = args.func(args)
    except MissionError as exc:
        for line in str(exc).splitlines() or [""]:  # a scenario with several problems: one line each
            print(f"mission {args.command}: error: {line}", file=sys.stderr)
        return 2
    except OSError as exc:  # files and sockets at the edges: still one line, not a traceback
        where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"mission {args.command}: error:{where} {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"mission {args.command}: interrupted", file=sys.stderr)
        return 130
    return int(code or 0)


def run_one(name: str) -> int:
    """`python -m mission.cli.<name> ARGS`: one sub-command, with the same error handling, without
    importing the others (`mission swarm` and the tests start processes this way)."""
    return main([name, *sys.argv[1:]], only=name)


if __name__ == "__main__":
    sys.exit(main())
