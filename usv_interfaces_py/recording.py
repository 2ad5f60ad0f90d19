"""Record to a rosbag2 bag with MCAP storage (what ``ros2 bag record -s mcap`` writes).

The bag is a directory ``<path>/`` holding ``<name>.mcap`` and ``metadata.yaml``,
written by ``rosbags.rosbag2.Writer(path, version=9, storage_plugin=MCAP)`` with
message definitions and RIHS01 hashes from the ROS 2 Jazzy typestore. Messages
are raw CDR bytes, exactly what DDS delivers to a ``raw=True`` subscription and
what ``rclpy.serialization.serialize_message`` returns.

Flushing
--------
rosbags' MCAP storage keeps the open chunk (up to 1 MiB) in memory. The recorder
closes that chunk and flushes the file to the OS at least every
``flush_interval_s`` (default 1.0 s wall clock): on a :meth:`~BagRecorder.write`
when that much time has passed since the last flush, and from a daemon timer
thread (``usv-bag-flush``) so a quiet topic is flushed too. Each flush writes one
MCAP chunk (with its message indexes), so a 1 s interval costs about one chunk
per second. A flush does not ``fsync``: the data survive the death of the process,
not necessarily a power loss or kernel crash.

``metadata.yaml`` is written when the bag is opened -- zero messages, no topics,
and ``custom_data`` ``usv_bag_state: recording`` (:data:`BAG_STATE_KEY`) -- and
rewritten by rosbags in :meth:`~BagRecorder.close` (without that key). The MCAP
summary and footer are written only by ``close()``.

Shutdown
--------
A bag is complete only once :meth:`BagRecorder.close` has run. Therefore:

* **In an rclpy node**, keep rclpy's own signal handlers (the default of
  ``rclpy.init()``): on SIGINT *and* SIGTERM they shut the context down and
  ``rclpy.spin`` raises ``ExternalShutdownException``. Close in a ``finally``::

      rclpy.init()   # rclpy 7.1 (Jazzy): returns None, no ``with rclpy.init():``
      node = PlannerNode()
      recorder = BagRecorder(bag_dir)
      try:
          spin_until_shutdown(node)   # usv_interfaces_py.spin: also absorbs rclpy#1166
      finally:
          recorder.close()   # idempotent
          node.destroy_node()
          rclpy.try_shutdown()

* **In a plain Python process** (offline tools, tests), call
  :func:`install_shutdown_handlers`: SIGINT/SIGTERM close the recorder and then
  raise ``KeyboardInterrupt`` / ``SystemExit``. It refuses to replace handlers
  installed outside Python (rclpy's), which would stop rclpy's executor from
  waking up; call it before ``rclpy.init()`` if you want both.

SIGKILL (or a crash) leaves an MCAP file without summary or footer (neither
rosbags nor ``mcap_ros2`` can open it) holding every message written up to the
last flush -- all but at most the last ``flush_interval_s`` -- and the
provisional ``metadata.yaml``. :func:`usv_interfaces_py.recovery.recover_bag`
(console script ``usv_bag_recover BAG``) rebuilds a complete bag from it.

Writes after ``close()`` (e.g. an executor thread racing the shutdown) are
dropped and counted in :attr:`BagRecorder.dropped`; they do not raise.
"""

from __future__ import annotations

import atexit
import signal
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.rosbag2.storage_mcap import McapWriter
from rosbags.typesys import Stores, get_typestore

from .errors import RecorderError
from .topics import CLOCK, DEFAULT_DEPTH, HISTORY_TOPICS, LATCHED_TOPICS

if TYPE_CHECKING:
    from types import FrameType
    from typing import Self

    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from rclpy.subscription import Subscription
    from rosbags.interfaces import Connection
    from rosbags.typesys.store import Typestore

__all__ = [
    'BAG_STATE_KEY',
    'BagRecorder',
    'install_shutdown_handlers',
    'message_definition',
    'msg_type_name',
    'qos_to_rosbags',
    'record_subscription',
]

_ZERO = QosTime(0, 0)

#: ``custom_data`` key of the provisional ``metadata.yaml`` written at open
#: (value ``'recording'``); ``close()`` rewrites the file without it, and
#: :mod:`.recovery` sets it to ``'recovered'``.
BAG_STATE_KEY = 'usv_bag_state'


def msg_type_name(msg_or_type: Any) -> str:
    """``'pkg/msg/Name'`` of a message instance, class, or type string (``pkg/Name`` accepted)."""
    if isinstance(msg_or_type, str):
        parts = msg_or_type.split('/')
        if len(parts) == 2:
            return f'{parts[0]}/msg/{parts[1]}'
        if len(parts) == 3:
            return msg_or_type
        msg = f'not a ROS message type name: {msg_or_type!r} (expected "pkg/msg/Name")'
        raise RecorderError(msg)
    cls = msg_or_type if isinstance(msg_or_type, type) else type(msg_or_type)
    module = cls.__module__.split('.')
    if len(module) < 2 or module[1] not in {'msg', 'srv', 'action'}:
        msg = f'{cls!r} is not a generated ROS message class (module {cls.__module__})'
        raise RecorderError(msg)
    return f'{module[0]}/{module[1]}/{cls.__name__}'


_JAZZY: Typestore | None = None


def message_definition(msg_type: str, *, typestore: Typestore | None = None) -> str:
    """The ``ros2msg`` schema of ``msg_type`` (``package/msg/Name``) exactly as the recorder
    writes it into MCAP: the ``.msg`` text followed by each dependency after a ``=====``
    line and ``MSG: package/Name`` (rosbags' ``generate_msgdef``, the concatenated format
    of rosbag2's MCAP storage and of Foxglove's ``ros2msg`` schemas), from the ROS 2 Jazzy
    typestore unless ``typestore`` is given.

    Raises:
        RecorderError: ``msg_type`` is not in the typestore.
    """
    global _JAZZY  # one typestore per process, built on first use
    if typestore is None:
        if _JAZZY is None:
            _JAZZY = get_typestore(Stores.ROS2_JAZZY)
        typestore = _JAZZY
    if msg_type not in typestore.fielddefs:
        msg = f'message type {msg_type!r} is not in the typestore'
        raise RecorderError(msg)
    text, _ = typestore.generate_msgdef(msg_type, ros_version=2)
    return text


def _duration(d: Any) -> QosTime:
    ns = int(getattr(d, 'nanoseconds', 0))
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def qos_to_rosbags(qos: QoSProfile | Qos | None, *, topic: str = '') -> Qos:
    """An rclpy ``QoSProfile`` as the rosbags ``Qos`` stored in ``offered_qos_profiles``.

    ``None`` gives the profile the project's publishers of ``topic`` offer (latched,
    clock, history or default: :func:`.topics.publisher_qos`) without importing rclpy.
    rclpy's and rosbag2's policy enums share their integer values.
    """
    if isinstance(qos, Qos):
        return qos
    if qos is None:
        if topic in LATCHED_TOPICS:
            return Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE,
                       QosDurability.TRANSIENT_LOCAL, _ZERO, _ZERO, QosLiveliness.AUTOMATIC,
                       _ZERO, False)
        if topic == CLOCK:
            return Qos(QosHistory.KEEP_LAST, 1, QosReliability.BEST_EFFORT,
                       QosDurability.VOLATILE, _ZERO, _ZERO, QosLiveliness.AUTOMATIC,
                       _ZERO, False)
        durability = (QosDurability.TRANSIENT_LOCAL if topic in HISTORY_TOPICS
                      else QosDurability.VOLATILE)
        return Qos(QosHistory.KEEP_LAST, DEFAULT_DEPTH, QosReliability.RELIABLE, durability,
                   _ZERO, _ZERO, QosLiveliness.AUTOMATIC, _ZERO, False)
    return Qos(
        QosHistory(int(qos.history)),
        int(qos.depth),
        QosReliability(int(qos.reliability)),
        QosDurability(int(qos.durability)),
        _duration(qos.deadline),
        _duration(qos.lifespan),
        QosLiveliness(int(qos.liveliness)),
        _duration(qos.liveliness_lease_duration),
        bool(qos.avoid_ros_namespace_conventions),
    )


class BagRecorder:
    """Thread-safe rosbag2/MCAP writer of raw CDR messages; opens on construction.

    Args:
        path: Bag directory to create; must not exist.
        typestore: Source of message definitions (default: ROS 2 Jazzy).
        custom_data: Strings stored in ``metadata.yaml`` ``custom_data``
            (the key :data:`BAG_STATE_KEY` is reserved).
        flush_interval_s: Longest wall-clock time [s] a written message stays
            in memory before it reaches the file (see the module docstring);
            a SIGKILL loses at most this much (plus thread-scheduling delay).
            Must be > 0.

    Use as a context manager or call :meth:`close` (idempotent). The context
    manager always closes -- also on exceptions -- so the bag stays readable.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        typestore: Typestore | None = None,
        custom_data: Mapping[str, str] | None = None,
        flush_interval_s: float = 1.0,
    ) -> None:
        if not flush_interval_s > 0:
            msg = f'flush_interval_s must be > 0, got {flush_interval_s!r}'
            raise RecorderError(msg)
        if custom_data and BAG_STATE_KEY in custom_data:
            msg = f'custom_data key {BAG_STATE_KEY!r} is reserved for the recorder'
            raise RecorderError(msg)
        self._path = Path(path)
        self._flush_interval = float(flush_interval_s)
        self._typestore = typestore if typestore is not None else get_typestore(Stores.ROS2_JAZZY)
        # Re-entrant: a signal handler on the main thread may close() while the
        # main thread is between acquiring and releasing (see install_shutdown_handlers).
        self._lock = threading.RLock()
        self._connections: dict[str, Connection] = {}
        self._counts: dict[str, int] = {}
        self._dropped = 0
        self._owner: int | None = None
        self._deferred_signal: int | None = None
        self._on_deferred: Callable[[int], None] | None = None
        try:
            self._writer: Writer | None = Writer(
                self._path, version=9, storage_plugin=StoragePlugin.MCAP
            )
            for key, value in (custom_data or {}).items():
                self._writer.set_custom_data(key, value)
            self._writer.open()
        except WriterError as exc:
            msg = f'cannot create bag {self._path}: {exc} (choose a new directory)'
            raise RecorderError(msg) from exc
        self._storage = self._writer.storage
        # Flushing closes the open chunk through rosbags' McapWriter (rosbags is
        # pinned, see requirements.txt); fail here rather than record unflushed.
        if not (isinstance(self._storage, McapWriter)
                and callable(getattr(self._storage, 'close_chunk', None))):
            self._writer.abort()
            msg = f'rosbags MCAP storage {type(self._storage)!r} cannot close a chunk early'
            raise RecorderError(msg)
        _write_provisional_metadata(self._path, self._storage.path.name,
                                    dict(custom_data or {}))
        self._last_flush = time.monotonic()
        self._flush_locked()  # the MCAP header reaches the file now
        self._stop = threading.Event()
        self._flusher = threading.Thread(target=self._flush_loop, name='usv-bag-flush',
                                         daemon=True)
        self._flusher.start()

    # --- properties -----------------------------------------------------------------
    @property
    def path(self) -> Path:
        """The bag directory."""
        return self._path

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has run."""
        return self._writer is None

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic (a copy)."""
        with self._lock:
            return dict(self._counts)

    @property
    def dropped(self) -> int:
        """Messages offered after :meth:`close` and not written."""
        return self._dropped

    # --- flushing -------------------------------------------------------------------
    def _flush_locked(self) -> None:
        """Close the open chunk if it holds messages, flush the file (lock held)."""
        storage: Any = self._storage  # mcap's writer internals (untyped)
        if storage.chunk.msgs:  # schema/channel records alone wait for the next message
            storage.close_chunk()
        storage.bio.flush()
        self._last_flush = time.monotonic()

    def _flush_loop(self) -> None:
        """Timer thread: flush whenever ``flush_interval_s`` passed since the last flush."""
        wait = self._flush_interval
        while not self._stop.wait(wait):
            with self._lock:
                if self._writer is None:
                    return
                due = self._last_flush + self._flush_interval - time.monotonic()
                if due <= 0:
                    self._flush_locked()
                    due = self._flush_interval
            wait = due

    # --- writing --------------------------------------------------------------------
    def _connection(self, topic: str, msg_type: str, qos: QoSProfile | Qos | None) -> Connection:
        conn = self._connections.get(topic)
        if conn is not None:
            if conn.msgtype != msg_type:
                msg = (f'topic {topic!r} already recorded as {conn.msgtype}, '
                       f'cannot also record {msg_type}')
                raise RecorderError(msg)
            return conn
        if msg_type not in self._typestore.fielddefs:
            msg = (f'message type {msg_type!r} is not in the recorder typestore; register it '
                   f'(rosbags.typesys.get_types_from_msg) and pass typestore=')
            raise RecorderError(msg)
        assert self._writer is not None
        conn = self._writer.add_connection(
            topic, msg_type, typestore=self._typestore,
            offered_qos_profiles=[qos_to_rosbags(qos, topic=topic)],
        )
        self._connections[topic] = conn
        self._counts[topic] = 0
        return conn

    def write(
        self,
        topic: str,
        msg_type: str,
        data: bytes | memoryview,
        timestamp_ns: int,
        *,
        qos: QoSProfile | Qos | None = None,
    ) -> bool:
        """Write one CDR-serialised message received at ``timestamp_ns`` [ns].

        The topic's connection is added on its first write, with ``qos`` (or the
        project's profile for the topic) as its offered QoS. Returns False, and
        writes nothing, if the recorder is already closed.
        """
        msg_type = msg_type_name(msg_type)
        with self._lock:
            self._owner = threading.get_ident()  # first: a signal before this closes cleanly
            try:
                if self._writer is None:
                    self._dropped += 1
                    return False
                conn = self._connection(topic, msg_type, qos)
                self._writer.write(conn, int(timestamp_ns), data)
                self._counts[topic] += 1
                if time.monotonic() - self._last_flush >= self._flush_interval:
                    self._flush_locked()
            finally:
                self._owner = None
        self._handle_deferred_signal()
        return True

    def write_msg(
        self,
        topic: str,
        msg: Any,
        t_ns: int,
        *,
        qos: QoSProfile | Qos | None = None,
    ) -> bool:
        """Serialise an rclpy message with ``rclpy.serialization`` and :meth:`write` it."""
        from rclpy.serialization import serialize_message

        return self.write(topic, msg_type_name(msg), serialize_message(msg), t_ns, qos=qos)

    def close(self) -> None:
        """Finish the MCAP file and write ``metadata.yaml``; later calls do nothing."""
        with self._lock:
            self._owner = threading.get_ident()
            try:
                writer, self._writer = self._writer, None
                if writer is not None:
                    self._stop.set()
                    writer.close()
            finally:
                self._owner = None
        # Outside the lock: the timer thread may be waiting for it (it then sees
        # the recorder closed and returns).
        if self._flusher is not threading.current_thread():
            self._flusher.join(timeout=5.0)
        self._handle_deferred_signal()

    # --- signals (see install_shutdown_handlers) ------------------------------------
    def _busy_on_this_thread(self) -> bool:
        return self._owner == threading.get_ident()

    def _defer_signal(self, signum: int, action: Callable[[int], None]) -> None:
        self._deferred_signal = signum
        self._on_deferred = action

    def _handle_deferred_signal(self) -> None:
        signum, action = self._deferred_signal, self._on_deferred
        if signum is not None and action is not None and threading.current_thread() is \
                threading.main_thread():
            self._deferred_signal = self._on_deferred = None
            action(signum)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = 'closed' if self.closed else 'open'
        return f'BagRecorder({str(self._path)!r}, {state}, {sum(self._counts.values())} msgs)'


def _write_provisional_metadata(bag_dir: Path, mcap_name: str,
                                custom_data: dict[str, str]) -> None:
    """``metadata.yaml`` of an open bag: rosbag2 version 9 layout, zero messages."""
    zero = {'nanoseconds': 0}
    info = {
        'version': 9,
        'storage_identifier': 'mcap',
        'relative_file_paths': [mcap_name],
        'duration': zero,
        'starting_time': {'nanoseconds_since_epoch': 0},
        'message_count': 0,
        'topics_with_message_count': [],
        'compression_format': '',
        'compression_mode': '',
        'files': [{'path': mcap_name, 'starting_time': {'nanoseconds_since_epoch': 0},
                   'duration': zero, 'message_count': 0}],
        'custom_data': {**custom_data, BAG_STATE_KEY: 'recording'},
        'ros_distro': 'rosbags',
    }
    tmp = bag_dir / 'metadata.yaml.tmp'
    tmp.write_text(yaml.safe_dump({'rosbag2_bagfile_information': info}), 'utf8')
    tmp.replace(bag_dir / 'metadata.yaml')


def install_shutdown_handlers(
    recorder: BagRecorder,
    *,
    signals: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM),
) -> Callable[[], None]:
    """Close ``recorder`` on SIGINT/SIGTERM, then raise KeyboardInterrupt / SystemExit.

    For processes without rclpy's signal handling (see the module docstring). If
    the previous handler was a Python callable other than the defaults, it is
    called after closing instead of raising. Also registers ``recorder.close``
    with :mod:`atexit`. A signal that arrives while the main thread is inside
    :meth:`BagRecorder.write` or ``close`` is handled when that call returns. Must be called
    from the main thread. Returns a function that restores the previous handlers.

    Raises:
        RecorderError: a handler installed outside Python (e.g. by ``rclpy.init``)
            is in place; close the recorder in a ``finally`` instead.
    """
    previous: dict[int, Any] = {}
    for sig in signals:
        old = signal.getsignal(sig)
        if old is None:
            msg = (f'{sig.name} has a handler installed outside Python (rclpy.init installs '
                   f'one); call install_shutdown_handlers before rclpy.init, or close the '
                   f'recorder in a finally around rclpy.spin')
            raise RecorderError(msg)
        previous[int(sig)] = old

    def act(signum: int) -> None:
        recorder.close()
        old = previous.get(signum)
        if callable(old) and old is not signal.default_int_handler:
            old(signum, None)
            return
        if old == signal.SIG_IGN:
            return
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise SystemExit(128 + signum)

    def handler(signum: int, frame: FrameType | None) -> None:
        if recorder._busy_on_this_thread():  # cooperating class
            recorder._defer_signal(signum, act)
            return
        act(signum)

    for sig in signals:
        signal.signal(sig, handler)
    atexit.register(recorder.close)

    def restore() -> None:
        for signum, old in previous.items():
            signal.signal(signum, old)
        atexit.unregister(recorder.close)

    return restore


def record_subscription(
    node: Node,
    recorder: BagRecorder,
    topic: str,
    msg_type: Any,
    qos: QoSProfile | int,
    *,
    stamp_ns: Callable[[], int] | None = None,
    callback_group: Any = None,
) -> Subscription:
    """Subscribe ``raw=True`` and write every message's CDR bytes unchanged to ``recorder``.

    ``msg_type`` is a message class or ``'pkg/msg/Name'``. The bag timestamp is
    ``stamp_ns()`` if given, else the node clock's receive time (sim time under
    ``use_sim_time``; 0 before the first ``/clock``). Returns the subscription;
    keep a reference or destroy it with ``node.destroy_subscription``.
    """
    from rclpy.qos import QoSProfile as _QoSProfile

    from .bag import message_class

    cls = message_class(msg_type) if isinstance(msg_type, str) else msg_type
    type_name = msg_type_name(cls)
    profile = qos if isinstance(qos, _QoSProfile) else _QoSProfile(depth=int(qos))
    clock = node.get_clock()
    now = stamp_ns if stamp_ns is not None else (lambda: clock.now().nanoseconds)

    def on_message(data: bytes) -> None:
        recorder.write(topic, type_name, data, now(), qos=profile)

    return node.create_subscription(
        cls, topic, on_message, profile, raw=True, callback_group=callback_group
    )
