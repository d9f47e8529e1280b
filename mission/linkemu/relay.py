"""A userspace link emulator: UDP datagrams lost and delayed, TCP byte streams delayed, and any
host cut off on demand (a partition). It sits between two hosts' routers, which connect to it
instead of to each other (the kernel's netem is not available on these machines).

Both protocols: UDP datagrams are lost with probability P (only zenoh's best-effort data frames,
see below) and delayed; a TCP stream cannot lose bytes without breaking its framing, so there
loss is what TCP makes of it: a lost segment is retransmitted after the retransmission timeout
(doubling on each further loss) and holds back the bytes behind it. `mission swarm` meshes its
routers over TCP (why: :mod:`mission.swarm.mesh`). A partition drops UDP and closes (and
refuses) the pair's TCP connections, so no byte crosses while it lasts.

Times: ``LinkSpec`` delays are vehicle milliseconds, divided by ``time_scale`` here.
"""

from __future__ import annotations

import asyncio
import functools
import random
import socket
import threading
from collections import Counter
from dataclasses import dataclass, field

from mission.linkemu.spec import LinkSpec

# zenoh transport message ids (low 5 bits of a message's first byte) and the R flag (reliable
# channel) of FRAME/FRAGMENT. Only best-effort data may be lost: zenoh 1.10 also sends some
# reliable frames (declarations: key-expression mappings, subscriptions, liveliness tokens) and
# its keep-alives and handshakes over the UDP link and has no retransmission there, so losing
# those broke the bus for good in a probe (tokens never seen, samples delivered under the wrong
# key). A deployment keeps reliable traffic on TCP, where loss is only delay; the emulator
# reproduces exactly that: best-effort states lost with P, everything else delayed.
_FRAME, _FRAGMENT, _RELIABLE = 0x05, 0x06, 0x20
MIN_RTO_S = 0.2  # Linux's minimum TCP retransmission timeout (vehicle seconds here)
MAX_RETRANSMISSIONS = 2  # a loss episode costs at most RTO + 2 RTO (then the window is through)


def best_effort_data(datagram: bytes) -> bool:
    """True if a zenoh UDP datagram starts with a best-effort FRAME or FRAGMENT."""
    return bool(datagram) and (datagram[0] & 0x1F) in (_FRAME, _FRAGMENT) and not datagram[0] & _RELIABLE


@dataclass(frozen=True)
class Route:
    """Traffic of host pair ``pair`` arriving on ``listen_host`` goes to ``target``."""

    pair: tuple[int, int]
    proto: str  # "udp" | "tcp"
    listen_host: str
    target: tuple[str, int]


@dataclass
class PairStats:
    passed: int = 0
    lost: int = 0
    cut: int = 0


class Relay:
    """Every route of a run, served on one asyncio loop. Not thread-safe: use :class:`RelayThread`
    (or run :meth:`serve` on your own loop) and control it with :meth:`cut`/:meth:`heal`."""

    def __init__(self, routes: list[Route], spec: LinkSpec, time_scale: float = 1.0, seed: int | None = None):
        self.routes = list(routes)
        self.spec = spec
        self.time_scale = float(time_scale)
        self.rng = random.Random(seed)
        self.cut_hosts: set[int] = set()
        self.stats: dict[tuple[int, int], PairStats] = {r.pair: PairStats() for r in routes}
        self.ports: list[int] = []
        self._tcp: dict[tuple[int, int], set[asyncio.StreamWriter]] = {}
        self._servers: list = []
        self._transports: list[asyncio.BaseTransport] = []

    # -- fate of one message --------------------------------------------------------------------

    def _blocked(self, pair: tuple[int, int]) -> bool:
        return pair[0] in self.cut_hosts or pair[1] in self.cut_hosts

    def _fate(self, pair: tuple[int, int], lossy: bool, stream: bool = False) -> float | None:
        """Wall-seconds delay for one message of ``pair``, or None if it is dropped. ``lossy``: a
        datagram that may be lost; ``stream``: a TCP chunk (delay only; see :meth:`_episode`)."""
        st = self.stats[pair]
        if self._blocked(pair):
            st.cut += 1
            return None
        if lossy:
            delay = self.spec.draw(self.rng)
            if delay is None:
                st.lost += 1
                return None
        else:
            delay = self.spec.delay_s(self.rng)
        st.passed += 1
        return delay / self.time_scale

    def _episode(self, st: PairStats) -> float:
        """Extra delay (vehicle s) of one round-trip window of a TCP stream on a lossy link: the
        window holds a lost segment with probability P, which costs one retransmission timeout,
        max(MIN_RTO, 4 x one-way delay), doubled for each further loss of the same segment (at
        most MAX_RETRANSMISSIONS). Decided once per window, so the loss process runs on vehicle
        time and does not depend on how finely the relay happens to read the stream."""
        extra, rto = 0.0, max(MIN_RTO_S, 4.0 * self.spec.delay_ms / 1000.0)
        for _ in range(MAX_RETRANSMISSIONS):
            if self.spec.loss <= 0 or self.rng.random() >= self.spec.loss:
                break
            st.lost += 1
            extra += rto
            rto *= 2.0
        return extra

    def window_s(self) -> float:
        """One round-trip window in wall seconds (at least 10 ms of vehicle time)."""
        return max(0.01, 2.0 * self.spec.delay_ms / 1000.0) / self.time_scale

    # -- control --------------------------------------------------------------------------------

    def cut(self, host: int) -> None:
        """Partition ``host`` from every other host until :meth:`heal`."""
        self.cut_hosts.add(host)
        for pair, writers in self._tcp.items():
            if self._blocked(pair):
                for w in list(writers):
                    w.transport.abort()

    def heal(self, host: int) -> None:
        self.cut_hosts.discard(host)

    def counters(self) -> dict[str, dict[str, int]]:
        return {f"{a}-{b}": vars(s).copy() for (a, b), s in self.stats.items()}

    # -- serving --------------------------------------------------------------------------------

    async def start(self) -> list[int]:
        """Bind every route (port 0); returns the listening ports in route order."""
        loop = asyncio.get_running_loop()
        for route in self.routes:
            if route.proto == "udp":
                transport, _ = await loop.create_datagram_endpoint(
                    functools.partial(_UdpListener, self, route), local_addr=(route.listen_host, 0)
                )
                self._transports.append(transport)
                self.ports.append(transport.get_extra_info("sockname")[1])
            elif route.proto == "tcp":
                server = await asyncio.start_server(
                    functools.partial(self._tcp_session, route), route.listen_host, 0, reuse_address=True
                )
                self._servers.append(server)
                self.ports.append(server.sockets[0].getsockname()[1])
            else:
                raise ValueError(f"unknown protocol {route.proto!r}")
        return list(self.ports)

    async def close(self) -> None:
        for t in self._transports:
            t.close()
        for s in self._servers:
            s.close()
        for writers in self._tcp.values():
            for w in list(writers):
                w.transport.abort()

    async def _tcp_session(self, route: Route, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        if self._blocked(route.pair):
            writer.transport.abort()
            return
        try:
            up_reader, up_writer = await asyncio.open_connection(*route.target, local_addr=(route.listen_host, 0))
        except OSError:
            writer.transport.abort()
            return
        live = self._tcp.setdefault(route.pair, set())
        live.update((writer, up_writer))
        try:
            await asyncio.gather(
                self._pump(route.pair, reader, up_writer),
                self._pump(route.pair, up_reader, writer),
                return_exceptions=True,
            )
        finally:
            for w in (writer, up_writer):
                live.discard(w)
                w.transport.abort()

    async def _pump(self, pair, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        """Copy one direction; each chunk waits its drawn delay, never overtaking the previous one."""
        loop = asyncio.get_running_loop()
        queue: asyncio.Queue = asyncio.Queue()

        async def deliver() -> None:
            while (item := await queue.get()) is not None:
                due, data = item
                if (wait := due - loop.time()) > 0:
                    await asyncio.sleep(wait)
                writer.write(data)
                await writer.drain()

        sender = asyncio.ensure_future(deliver())
        last_due, window_end, extra = 0.0, -1.0, 0.0
        try:
            while data := await reader.read(65536):
                delay = self._fate(pair, lossy=False, stream=True)
                if delay is None:  # cut mid-stream: the connection is being aborted anyway
                    break
                now = loop.time()
                if now >= window_end:
                    window_end, extra = now + self.window_s(), self._episode(self.stats[pair]) / self.time_scale
                    delay += extra  # bytes behind a retransmission wait for it (later ones via last_due)
                last_due = max(last_due, now + delay)
                queue.put_nowait((last_due, data))
        finally:
            queue.put_nowait(None)
            try:
                await sender
            finally:
                writer.transport.abort()


class _UdpListener(asyncio.DatagramProtocol):
    """The listening side of one UDP route; one upstream socket per client address, so the
    target sees a distinct (and stable) peer for each client, as without the relay."""

    def __init__(self, relay: Relay, route: Route):
        self.relay = relay
        self.route = route
        self.transport: asyncio.DatagramTransport | None = None
        self.upstream: dict[tuple, _UdpUpstream] = {}

    def connection_made(self, transport) -> None:
        self.transport = transport

    def datagram_received(self, data: bytes, addr) -> None:
        up = self.upstream.get(addr)
        if up is None:
            up = self.upstream[addr] = _UdpUpstream(self, addr)
            asyncio.ensure_future(up.open())
        delay = self.relay._fate(self.route.pair, lossy=best_effort_data(data))
        if delay is not None:
            asyncio.get_running_loop().call_later(delay, up.send, data)

    def reply(self, data: bytes, addr, lossy: bool) -> None:
        delay = self.relay._fate(self.route.pair, lossy=lossy)
        if delay is not None and self.transport is not None:
            asyncio.get_running_loop().call_later(delay, self.transport.sendto, data, addr)


class _UdpUpstream(asyncio.DatagramProtocol):
    def __init__(self, listener: _UdpListener, client):
        self.listener = listener
        self.client = client
        self.transport: asyncio.DatagramTransport | None = None
        self.pending: list[bytes] = []

    async def open(self) -> None:
        loop = asyncio.get_running_loop()
        try:
            await loop.create_datagram_endpoint(
                lambda: self, remote_addr=self.listener.route.target, local_addr=(self.listener.route.listen_host, 0)
            )
        except OSError:
            self.listener.upstream.pop(self.client, None)

    def connection_made(self, transport) -> None:
        self.transport = transport
        for data in self.pending:
            transport.sendto(data)
        self.pending.clear()

    def send(self, data: bytes) -> None:
        if self.transport is None:
            self.pending.append(data)
        else:
            self.transport.sendto(data)

    def datagram_received(self, data: bytes, addr) -> None:
        self.listener.reply(data, self.client, lossy=best_effort_data(data))

    def error_received(self, exc) -> None:
        pass  # ICMP port unreachable while the target restarts: the next datagram tries again


@dataclass
class RelayThread:
    """A :class:`Relay` on its own event-loop thread (the linkemu process and the unit tests)."""

    relay: Relay
    ports: list[int] = field(default_factory=list)
    _loop: asyncio.AbstractEventLoop | None = None
    _thread: threading.Thread | None = None

    def start(self, timeout_s: float = 10.0) -> list[int]:
        ready = threading.Event()
        failure: list[BaseException] = []

        def run() -> None:
            loop = self._loop = asyncio.new_event_loop()
            asyncio.set_event_loop(loop)
            try:
                self.ports = loop.run_until_complete(self.relay.start())
            except BaseException as exc:  # reported to the caller below
                failure.append(exc)
                ready.set()
                return
            ready.set()
            loop.run_forever()
            loop.run_until_complete(self.relay.close())
            pending = asyncio.all_tasks(loop)
            for task in pending:
                task.cancel()
            loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
            loop.close()

        self._thread = threading.Thread(target=run, name="linkemu", daemon=True)
        self._thread.start()
        if not ready.wait(timeout_s):
            raise TimeoutError("link emulator did not start")
        if failure:
            raise failure[0]
        return self.ports

    def call(self, fn, *args) -> None:
        """Run ``fn(*args)`` on the relay's loop (cut, heal)."""
        if self._loop is None:
            raise RuntimeError("link emulator is not running (start it first)")
        self._loop.call_soon_threadsafe(fn, *args)

    def stop(self) -> None:
        if self._loop is not None and self._thread is not None:
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(5.0)


def free_port(host: str, kind: int = socket.SOCK_STREAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def totals(relay: Relay) -> Counter:
    c: Counter = Counter()
    for s in relay.stats.values():
        c.update(vars(s))
    return c
