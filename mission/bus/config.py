"""Zenoh configuration for the swarm bus: a zenoh config file first, then our defaults where the
file is silent, then explicit flags.

Defaults (each only where the file does not set the key):
- ``mode``: ``client`` for aircraft sessions (behind a router: since zenoh 1.9 a router does not
  relay between two peers), ``router`` for ``mission bus``;
- ``scouting/multicast/enabled``: ``false`` (endpoints are explicit; no discovery traffic on a
  radio link);
- ``connect/endpoints``: ``tcp/127.0.0.1:7447``; ``listen/endpoints`` (router): the same.

Everything else (TLS/mTLS, user/password, access control, lease) comes from the file unchanged,
so security is switched on without code changes.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

import zenoh

from mission.bus.keys import KeySpace
from mission.errors import BusError

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
SESSION_MODES = ("client", "peer")

# zenoh's Rust runtimes for one aircraft session: everything on one worker thread (handed over to
# "app"), instead of five runtimes with six workers (app, acc, tx, net, and rx with two). An agent
# puts one state and hears one neighbour per tick; with the defaults each of those woke two or three
# zenoh threads, and on a 2-core machine flying 50 agents the wake-ups are the cost (measured with
# bench/bench_swarm.py, see the README). RON syntax of zenoh-runtime's ZENOH_RUNTIME variable.
ONE_RUNTIME_THREAD = "(rx: (handover: app), tx: (handover: app), net: (handover: app), acc: (handover: app))"
ZENOH_RUNTIME_ENV = "ZENOH_RUNTIME"

# zenoh error texts end in " at /root/.cargo/...rs:NN." source locations; users need only the message.
_SOURCE_LOCATION = re.compile(r"\s+at /\S+\.rs:\d+\.?")


_INNER_MESSAGE = re.compile(r'msg: "(.*?)"(?:, location|\s*\})')


def zenoh_error_text(exc: BaseException) -> str:
    """One readable line from a zenoh exception (source locations and Rust wrappers removed)."""
    text = _SOURCE_LOCATION.sub("", str(exc))
    inner = _INNER_MESSAGE.search(text)
    return " ".join((inner.group(1) if inner else text).split())


def use_one_runtime_thread() -> str:
    """Make this process's zenoh run on one worker thread (``ONE_RUNTIME_THREAD``), unless the
    user set ``ZENOH_RUNTIME`` (an empty value counts as unset: zenoh refuses it). zenoh reads the
    variable once, when its first session opens, so call this before that. Returns the value in
    force."""
    if not os.environ.get(ZENOH_RUNTIME_ENV, "").strip():
        os.environ[ZENOH_RUNTIME_ENV] = ONE_RUNTIME_THREAD
    return os.environ[ZENOH_RUNTIME_ENV]


@dataclass(frozen=True)
class BusConfig:
    """How one process joins the swarm bus.

    ``connect``: zenoh endpoints (``tcp/HOST:PORT``) to connect to (``--bus``); empty = the file's,
    else ``DEFAULT_ENDPOINT``. ``zenoh_config``: a zenoh json5 config file (``--zenoh-config``).
    ``mode``/``multicast_scouting``: None = the file's value, else client / off.
    ``state_ring``: capacity of the all-states ring buffer (samples held between two polls).
    ``clock_rate``: for an observer (no own vehicle clock), vehicle seconds per wall second of
    the swarm (its time scale), so a sender's clock running ahead can be caught; None: unknown.
    ``trust_dir``: the swarm's trust directory (:mod:`mission.bus.trust`: CA, signing roster and,
    for an aircraft, its own signing key): a signed bus, every state and presence claim signed by
    its aircraft and verified on receipt. None: an open bus (nothing signed, nothing verified).
    """

    swarm: str = "default"
    connect: tuple[str, ...] = ()
    zenoh_config: Path | None = None
    mode: str | None = None
    multicast_scouting: bool | None = None
    state_ring: int = 1024
    clock_rate: float | None = None
    trust_dir: Path | None = None

    def __post_init__(self) -> None:
        KeySpace(self.swarm)  # validates the name
        if self.mode is not None and self.mode not in SESSION_MODES:
            raise BusError(f"bus mode must be one of {', '.join(SESSION_MODES)}, got {self.mode!r}")
        if not isinstance(self.state_ring, int) or self.state_ring < 1:
            raise BusError(f"state_ring must be a positive integer, got {self.state_ring!r}")
        if self.clock_rate is not None and not self.clock_rate > 0:
            raise BusError(f"clock_rate must be > 0, got {self.clock_rate!r}")
        if isinstance(self.connect, str):
            object.__setattr__(self, "connect", (self.connect,))

    @property
    def keys(self) -> KeySpace:
        return KeySpace(self.swarm)


def _load(path: Path | None) -> zenoh.Config:
    if path is None:
        return zenoh.Config()
    path = Path(path)
    if not path.is_file():
        raise BusError(f"zenoh config file {path}: no such file")
    try:
        return zenoh.Config.from_file(str(path))
    except zenoh.ZError as exc:
        raise BusError(f"zenoh config file {path}: {zenoh_error_text(exc)}") from None


load_config_file = _load  # (public name: mission.bus.security reads what a file turns on)


def _set(conf: zenoh.Config, key: str, value: object, origin: str) -> None:
    try:
        conf.insert_json5(key, json.dumps(value))
    except zenoh.ZError as exc:
        raise BusError(f"{origin}: {key} = {value!r}: {zenoh_error_text(exc)}") from None


def _unset(conf: zenoh.Config, key: str) -> bool:
    return json.loads(conf.get_json(key)) in (None, [], {})


def session_config(config: BusConfig) -> zenoh.Config:
    """The zenoh.Config of an aircraft (or observer) session for ``config``."""
    conf = _load(config.zenoh_config)
    file_mode = json.loads(conf.get_json("mode"))
    if config.mode is not None:
        _set(conf, "mode", config.mode, "mode")
    elif file_mode is None:
        _set(conf, "mode", "client", "default mode")
    elif file_mode not in SESSION_MODES:
        raise BusError(
            f"zenoh config file {config.zenoh_config}: mode {file_mode!r} is not a session mode "
            f"({', '.join(SESSION_MODES)}); a router is `mission bus`"
        )
    if config.multicast_scouting is not None:
        _set(conf, "scouting/multicast/enabled", bool(config.multicast_scouting), "multicast scouting")
    elif _unset(conf, "scouting/multicast/enabled"):
        _set(conf, "scouting/multicast/enabled", False, "default multicast scouting")
    if config.connect:
        _set(conf, "connect/endpoints", list(config.connect), "--bus")
    elif _unset(conf, "connect/endpoints"):
        _set(conf, "connect/endpoints", [DEFAULT_ENDPOINT], "default endpoint")
    return conf


def router_config(listen: tuple[str, ...] = (), zenoh_config: Path | None = None) -> zenoh.Config:
    """The zenoh.Config of ``mission bus``: mode router, listening on ``listen`` (or the file's, or
    ``DEFAULT_ENDPOINT``), multicast scouting off unless the file turns it on."""
    conf = _load(zenoh_config)
    file_mode = json.loads(conf.get_json("mode"))
    if file_mode not in (None, "router"):
        raise BusError(f"zenoh config file {zenoh_config}: mode {file_mode!r}, but `mission bus` is a router")
    _set(conf, "mode", "router", "mode")
    if _unset(conf, "scouting/multicast/enabled"):
        _set(conf, "scouting/multicast/enabled", False, "default multicast scouting")
    if listen:
        _set(conf, "listen/endpoints", list(listen), "--listen")
    elif json.loads(conf.get_json("listen/endpoints")) == json.loads(zenoh.Config().get_json("listen/endpoints")):
        _set(conf, "listen/endpoints", [DEFAULT_ENDPOINT], "default listen endpoint")
    return conf
