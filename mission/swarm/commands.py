"""The command lines of `mission swarm`'s children, each built by one helper from a mapping of
the child CLI's argparse destinations to values.

A child is ``python -m MODULE ARGS``. Its ARGS are never spelled by hand: :func:`to_argv` turns
``{"time_scale": 2.0, "id": [1, 2]}`` into ``--time-scale 2.0 --id 1 --id 2``, and
tests/swarm/test_commands.py parses every command built here with the child's real parser and
checks each value comes back, so a renamed or retyped flag fails there, not in a running swarm.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from mission.faults.schedule import VEHICLE_CONTROL_FAULTS
from mission.swarm.options import STARTUP_TIMEOUT_S, SwarmOptions, vehicle_rt_priority


@dataclass(frozen=True)
class ChildCommand:
    """``python -m module`` with ``options`` ({argparse dest: value}) and ``extra`` raw words."""

    module: str
    options: Mapping[str, object]
    extra: tuple[str, ...] = field(default=())

    def argv(self) -> list[str]:
        return [*to_argv(self.options), *self.extra]


def to_argv(options: Mapping[str, object]) -> list[str]:
    """``--dest-with-dashes VALUE`` per option: None and False are left out (the CLI's default),
    True is a bare flag, a list or tuple repeats the flag per item (argparse's ``append``)."""
    argv: list[str] = []
    for dest, value in options.items():
        if value is None or value is False:
            continue
        flag = "--" + dest.replace("_", "-")
        if value is True:
            argv.append(flag)
        elif isinstance(value, (list, tuple)):
            for item in value:
                argv += [flag, _word(item)]
        else:
            argv += [flag, _word(value)]
    return argv


def _word(value: object) -> str:
    if isinstance(value, bool):
        raise TypeError(f"a flag's value cannot be a bool inside a list: {value!r}")
    # repr of a float reads back exactly (":g" would round 1234567.0 to 1.23457e+06).
    return repr(value) if isinstance(value, float) else str(value)


def router_command(zenoh_config: Path, listen: list[str], peers: list[str], insecure: bool) -> ChildCommand:
    """`mission bus`: one zenoh router listening on ``listen``, meshed with ``peers``; ``insecure``
    for a run without keys (the bus commands refuse an open bus unless told so)."""
    return ChildCommand(
        "mission.cli.bus",
        {"zenoh_config": zenoh_config, "listen": listen, "peer_router": peers, "insecure": insecure},
    )


def vehicle_command(opts: SwarmOptions, ids: list[int], address: str, signing_key: Path | None) -> ChildCommand:
    """`mission vehicle` serving aircraft ``ids`` (several: mock vehicles sharing one process) on a
    free UDP port of ``address``, held until armed, its .tlog beside the agents' logs."""
    mock = opts.backend == "mock"
    return ChildCommand(
        "mission.cli.vehicle",
        {
            "scenario": opts.scenario_path,
            "id": list(ids),
            "backend": opts.backend,
            "mavlink": [f"udpin:{address}:0"],
            "time_scale": float(opts.time_scale),
            "hold_until_armed": True,
            "tlog_dir": opts.log_dir,
            "signing_key": signing_key,
            "roll_rate": float(opts.roll_rate_dps) if mock and opts.roll_rate_dps is not None else None,
            "profile": opts.vehicle_profile if opts.vehicle_profile != "arduplane" else None,
            "rt_priority": vehicle_rt_priority(opts.rt_priority) if opts.rt_priority is not None else None,
            "control_stdin": needs_vehicle_control(opts),
        },
    )


def needs_vehicle_control(opts: SwarmOptions) -> bool:
    """Does the fault schedule reach into the vehicles (``rc-loss``: their RC link)?"""
    return any(f.action in VEHICLE_CONTROL_FAULTS for f in opts.faults or ())


@dataclass(frozen=True)
class AgentPlace:
    """Where aircraft ``id``'s agent finds its vehicle and the bus."""

    id: int
    vehicle_url: str
    bus_endpoint: str
    zenoh_config: Path
    swarm: str


def agent_command(
    opts: SwarmOptions,
    place: AgentPlace,
    formation_s: float,
    stale_s: float,
    signing_key: Path | None,
    bus_keys: Path | None,
) -> ChildCommand:
    """`mission start` for one aircraft: it takes control only once the whole swarm is on the bus
    (all arm together) and skips the go/no-go checks (simulated vehicles made from this scenario;
    see `mission preflight`). ``bus_keys``: its trust directory (signed state); None: ``--insecure``."""
    return ChildCommand(
        "mission.cli.start",
        {
            "scenario": opts.scenario_path,
            "id": place.id,
            "vehicle": place.vehicle_url,
            "bus": [place.bus_endpoint],
            "zenoh_config": place.zenoh_config,
            "bus_keys": bus_keys,
            "insecure": bus_keys is None,
            "swarm": place.swarm,
            "log_dir": opts.log_dir,
            "formation_timeout": float(formation_s),
            "stale_timeout": float(stale_s),
            "wait_for_swarm": STARTUP_TIMEOUT_S,
            "signing_key": signing_key,
            "rt_priority": opts.rt_priority,
            "skip_preflight": True,
        },
        extra=tuple(opts.extra_agent_args.get(place.id, ())),
    )


def monitor_command(
    bus_endpoint: str, swarm: str, port: int, scenario: Path, zenoh_config: Path | None, bus_keys: Path | None
) -> ChildCommand:
    """`mission monitor` on the swarm's bus, serving on ``port`` (0: any free one); ``bus_keys`` as
    for :func:`agent_command`."""
    options = {"bus": [bus_endpoint], "swarm": swarm, "port": port, "scenario": scenario, "zenoh_config": zenoh_config}
    return ChildCommand("mission.cli.monitor", {**options, "bus_keys": bus_keys, "insecure": bus_keys is None})


def relay_command(link: str, time_scale: float, seed: int, routes: list[dict]) -> ChildCommand:
    """The link emulator (``python -m mission.linkemu``) relaying ``routes`` with impairment ``link``."""
    return ChildCommand(
        "mission.linkemu",
        {"link": link, "time_scale": float(time_scale), "seed": seed, "routes": json.dumps(routes)},
    )
