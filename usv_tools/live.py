"""``usv_live``: watch a run live in the Foxglove app — a bridge from the ROS 2 graph to the
Foxglove WebSocket protocol (``foxglove-sdk``).

    usv_live [--port 8765] [--host 127.0.0.1]      # or: usv_demo --foxglove [PORT]

Serves the run's topics (:data:`BRIDGED_TOPICS`: ``/usv/odom``, ``/obstacles/tracks``,
``/obstacles/static``, ``/plan``, ``/plan/markers``, ``/scene/markers``, ``/diagnostics``,
``/usv/power``) as ROS 2 channels: each channel's schema is the topic type's ``.msg``
definition with its dependencies (``ros2msg``, the concatenated text the recorder writes into
MCAP: :func:`usv_interfaces_py.recording.message_definition`) and each message is the CDR
bytes as the node published them (raw subscriptions: nothing is decoded or re-encoded). The
server advertises the ``time`` capability and broadcasts the sim time (the latest header stamp
of the stamped topics, read from the CDR bytes in place), so the app's clock is the
simulation's; each message is logged at that sim time.

It listens on 127.0.0.1 (this machine only) unless ``--host`` says otherwise. In the
Foxglove app: *Open connection* -> *Foxglove WebSocket* -> ``ws://localhost:8765``; the
layout ``docs/foxglove_layout.json`` (import it from the app's *Layouts* menu) shows the 3D
scene, speed and energy plots and the diagnostics.

The bridge listens on its own rclpy context (``ROS_DOMAIN_ID`` from the environment, as
``usv_demo`` prints it) and never publishes to the graph.

QoS: reliable, keep-last :data:`SUBSCRIPTION_DEPTH`, and transient-local where the topic's
publishers offer it, so that what a node sends before DDS discovery has matched it to the
bridge (its first ~0.1 s; issue #21) comes as the writer's history when the match happens.
Our nodes' publishers offer it on every bridged topic
(:func:`usv_interfaces_py.topics.offers_history`): latched ``/plan`` and
``/obstacles/static``, keep-last 10 on the others. A transient-local subscription does not
match a volatile publisher (``usv_replay``'s, a foreign node's): at start the bridge
subscribes volatile where a publisher it already sees offers volatile, transient-local
where all of them offer transient-local or (none seen yet, e.g. started before the nodes)
where the contract says they will; a volatile publisher that appears later raises the
subscription's incompatible-QoS event (policy DURABILITY) and the bridge then re-subscribes
that topic volatile for good (one line on stderr). That switch is not seamless: what the
old subscription had not handed over, and what is published before DDS has matched the new
one, is lost, as on any volatile subscription.
"""

from __future__ import annotations

import os
import struct
import sys
import threading
import time
from collections import Counter

from usv_interfaces_py import topics as tp

from .cli import Parser, port

__all__ = ['BRIDGED_TOPICS', 'DEFAULT_PORT', 'LiveBridge', 'main']

#: what the bridge serves (SPEC §4's topics, and the simulator's scene)
BRIDGED_TOPICS: tuple[str, ...] = tp.LIVE_TOPICS
#: the Foxglove WebSocket protocol's usual port (the app's default connection)
DEFAULT_PORT = 8765
#: messages buffered per client before the server drops the oldest (foxglove-sdk's
#: ``message_backlog_size``; its default is 1024)
BACKLOG = 4096
#: the bridge's subscription depth (keep-last), every topic: at 100x real time /usv/odom,
#: /obstacles/tracks and /usv/power come at 1000 messages per wall second each, and a
#: keep-last queue overwrites what the executor has not taken yet
SUBSCRIPTION_DEPTH = 5000
#: [s wall] on close, the bridge forwards what its subscriptions still hold until they have
#: handed over nothing for this long (at most :data:`DRAIN_MAX_S`)
DRAIN_IDLE_S = 0.3
DRAIN_MAX_S = 10.0
_TIME_BROADCAST_S = 0.05  # [s wall] at most 20 time updates a second
#: topics whose message starts with a std_msgs/Header: in little-endian CDR its stamp (int32
#: sec, uint32 nanosec) follows the 4-byte encapsulation header
_STAMPED = frozenset({tp.ODOM, tp.TRACKS, tp.STATIC, tp.PLAN, tp.DIAGNOSTICS})
_STAMP = struct.Struct('<iI')


class LiveBridge:
    """The bridge: a Foxglove WebSocket server fed by raw subscriptions to :data:`BRIDGED_TOPICS`.

    ``with LiveBridge(port=0) as bridge:`` starts it (``port`` 0: any free port, then
    :attr:`port`); :attr:`counts` are the messages logged per topic.
    """

    def __init__(self, *, host: str = '127.0.0.1', port: int = DEFAULT_PORT,
                 topics: tuple[str, ...] = BRIDGED_TOPICS, name: str = 'usv_planner',
                 backlog: int = BACKLOG) -> None:
        self.host, self.requested_port, self.topics = host, int(port), tuple(topics)
        self.name, self.backlog = name, int(backlog)
        self.counts: Counter[str] = Counter()
        self.port: int | None = None
        self._server = None
        self._ctx = None
        self._thread: threading.Thread | None = None
        self._sim_ns = 0
        self._last_time_wall = 0.0
        #: topic -> 'transient_local' or 'volatile': the durability each topic is subscribed
        self.durability: dict[str, str] = {}
        self._subs: dict = {}
        self._to_volatile: set[str] = set()  # topics whose switch is due (executor thread)

    # -- life cycle ---------------------------------------------------------------------
    def start(self) -> LiveBridge:
        import foxglove
        import rclpy

        from usv_interfaces_py.recording import message_definition

        self._fox = foxglove.Context()
        self._channels = {}
        for topic in self.topics:
            msg_type = tp.TOPIC_TYPES[topic]
            schema = foxglove.Schema(name=msg_type, encoding='ros2msg',
                                     data=message_definition(msg_type).encode())
            self._channels[topic] = foxglove.Channel(topic, schema=schema,
                                                     message_encoding='cdr',
                                                     context=self._fox)
        self._server = foxglove.start_server(
            name=self.name, host=self.host, port=self.requested_port, context=self._fox,
            capabilities=[foxglove.Capability.Time], supported_encodings=['cdr'],
            message_backlog_size=self.backlog)
        self.port = self._server.port
        self._ctx = rclpy.Context()
        rclpy.init(context=self._ctx, signal_handler_options=_no_signal_handlers())
        self._node = rclpy.create_node(tp.LIVE_BRIDGE_NODE, context=self._ctx)
        for topic in self.topics:
            self._subscribe(topic, transient=self._publishers_offer_history(topic))
        self._exec = _executor(self._ctx)
        self._exec.add_node(self._node)
        self._thread = threading.Thread(target=self._spin, name='usv-live-bridge',
                                        daemon=True)
        self._thread.start()
        return self

    def close(self, *, drain: bool = False) -> None:
        """Stop the subscriptions and the server; with ``drain`` (the nodes have ended, as at
        the end of a ``usv_demo`` run), first hand over what the subscriptions still hold
        (:meth:`drain`). Without it (``usv_live``'s Ctrl-C while nodes still publish, where a
        drain would last its whole bound) what is queued is dropped."""
        if drain and self._thread is not None and self._thread.is_alive():
            self.drain()
        ctx, self._ctx = self._ctx, None
        if ctx is not None:
            try:
                ctx.try_shutdown()
            except Exception:  # shut down under us
                pass
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        if ctx is not None:
            try:
                self._exec.shutdown()
                self._node.destroy_node()
            except Exception:
                pass
        if self._server is not None:
            server, self._server = self._server, None
            server.stop()

    def drain(self, idle_s: float = DRAIN_IDLE_S, max_s: float = DRAIN_MAX_S) -> int:
        """Wait until the subscriptions have handed over nothing for ``idle_s`` [s wall] (at
        most ``max_s``): at 100x real time the executor runs behind the publishers, and what
        their last seconds sent is still queued when the nodes end. Returns the messages
        logged meanwhile."""
        start = last = sum(self.counts.values())
        t_last = t0 = time.monotonic()
        while time.monotonic() - t0 < max_s:
            time.sleep(0.05)
            n = sum(self.counts.values())
            now = time.monotonic()
            if n != last:
                last, t_last = n, now
            elif now - t_last >= idle_s:
                break
        return last - start

    def __enter__(self) -> LiveBridge:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def subscribed(self, topic: str) -> bool:
        """Whether a client of the server is subscribed to ``topic``'s channel now."""
        return bool(self._channels[topic].has_sinks())

    @property
    def url(self) -> str:
        return f'ws://{self.host}:{self.port}'

    # -- subscriptions ------------------------------------------------------------------
    def _publishers_offer_history(self, topic: str) -> bool:
        """Subscribe ``topic`` transient-local? Yes if every publisher seen so far offers
        it; with none seen yet (discovery takes a moment), what the contract says ours do."""
        from rclpy.qos import DurabilityPolicy

        infos = self._node.get_publishers_info_by_topic(topic)
        if not infos:
            return tp.offers_history(topic)
        return all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)

    def _subscribe(self, topic: str, *, transient: bool) -> None:
        from rclpy.event_handler import SubscriptionEventCallbacks
        from rclpy.qos import DurabilityPolicy

        qos = tp.qos_for(topic)
        qos.depth = max(qos.depth, SUBSCRIPTION_DEPTH)  # a busy moment drops nothing
        qos.durability = (DurabilityPolicy.TRANSIENT_LOCAL if transient
                          else DurabilityPolicy.VOLATILE)
        events = None
        if transient:
            events = SubscriptionEventCallbacks(
                incompatible_qos=lambda status, t=topic: self._on_incompatible(t, status))
        self._subs[topic] = self._node.create_subscription(
            _message_class(tp.TOPIC_TYPES[topic]), topic, self._forwarder(topic), qos,
            raw=True, event_callbacks=events)
        self.durability[topic] = 'transient_local' if transient else 'volatile'

    def _on_incompatible(self, topic: str, status) -> None:
        """A publisher this transient-local subscription cannot match: if the policy at odds
        is durability (a volatile publisher), the topic is re-subscribed volatile."""
        from rclpy.qos import QoSPolicyKind

        if int(status.last_policy_kind) == int(QoSPolicyKind.DURABILITY):
            self._to_volatile.add(topic)

    def _switch_to_volatile(self) -> None:
        """The switches :meth:`_on_incompatible` asked for, between two executor steps."""
        while self._to_volatile:
            topic = self._to_volatile.pop()
            if self.durability.get(topic) != 'transient_local':
                continue
            old = self._subs[topic]
            self._subscribe(topic, transient=False)
            self._node.destroy_subscription(old)
            print(f'usv_live: {topic}: a publisher offers volatile durability, which a '
                  'transient-local subscription does not match; re-subscribed volatile',
                  file=sys.stderr)

    # -- executor thread ----------------------------------------------------------------
    def _spin(self) -> None:
        try:
            while self._ctx is not None and self._ctx.ok():
                self._exec.spin_once(timeout_sec=0.1)
                if self._to_volatile:
                    self._switch_to_volatile()
        except Exception:  # the context was shut down under the executor
            pass

    def _forwarder(self, topic: str):
        channel = self._channels[topic]
        stamped = topic in _STAMPED

        def forward(data: bytes) -> None:
            data = bytes(data)
            if stamped and len(data) >= 12 and data[1] == 1:  # CDR_LE: the header stamp
                sec, nanosec = _STAMP.unpack_from(data, 4)
                self._advance_time(sec * 1_000_000_000 + nanosec)
            channel.log(data, log_time=self._sim_ns or time.time_ns())
            self.counts[topic] += 1

        return forward

    def _advance_time(self, sim_ns: int) -> None:
        if sim_ns <= self._sim_ns:
            return
        self._sim_ns = sim_ns
        now = time.monotonic()
        if now - self._last_time_wall >= _TIME_BROADCAST_S and self._server is not None:
            self._last_time_wall = now
            self._server.broadcast_time(sim_ns)


def _executor(context):
    """The bridge's executor: rclpy's EventsExecutor (C++, ``rclpy.experimental``) where this
    rclpy has it, else a SingleThreadedExecutor. At 100x real time the bridge takes about
    3,000 messages per wall second; a raw subscription costs 206 us of CPU per message under
    the SingleThreadedExecutor and 40 us under the EventsExecutor (``bench/bench_executor.py``),
    on two cores the simulator and the planner share."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:  # an rclpy without it
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor(context=context)
    return EventsExecutor(context=context)


def _no_signal_handlers():
    """rclpy's signal handlers stay the host process's (usv_demo's own, or rclpy's default
    once); a second context installs none."""
    from rclpy.signals import SignalHandlerOptions
    return SignalHandlerOptions.NO


def _message_class(msg_type: str):
    """The rclpy message class of ``package/msg/Name``."""
    import importlib

    pkg, _, name = msg_type.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


def main(argv: list[str] | None = None) -> int:
    """Console script ``usv_live``."""
    ap = Parser(prog='usv_live', description=__doc__.split('\n\n')[0],
                epilog='Exit code 0 after Ctrl-C; 2: a bad argument, or the port is taken\n'
                '(one line naming it).')
    ap.add_argument('--port', type=port, default=DEFAULT_PORT, metavar='PORT',
                    help='TCP port of the WebSocket server, 0 = any free port (default '
                    '%(default)s)')
    ap.add_argument('--host', default='127.0.0.1', metavar='HOST',
                    help='address to listen on (default %(default)s: this machine only; '
                    '0.0.0.0 = every interface, an explicit choice)')
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) or a bad argument (2, one line)
        return int(exc.code or 0)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    bridge = LiveBridge(host=args.host, port=args.port)
    try:
        bridge.start()
    except Exception as exc:  # a taken port, a bad address: one line
        print(f'usv_live: error: --host {args.host} --port {args.port}: cannot serve '
              f'({" ".join(str(exc).split())})', file=sys.stderr)
        bridge.close()
        return 2
    print(f'usv_live: serving {", ".join(bridge.topics)} on {bridge.url} (ROS_DOMAIN_ID='
          f'{os.environ.get("ROS_DOMAIN_ID", "0")}); Ctrl-C to stop', file=sys.stderr)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        bridge.close()
        print(f'usv_live: stopped; messages served: {dict(bridge.counts)}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
