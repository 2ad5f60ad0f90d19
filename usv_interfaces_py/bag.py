"""Read rosbag2 bags (MCAP or SQLite3) back into rclpy messages.

Raw records come from ``rosbags.rosbag2.Reader``; each is turned into an rclpy
message with ``rclpy.serialization.deserialize_message``. The message class is
imported from the type string (``'nav_msgs/msg/Path'`` -> ``nav_msgs.msg.Path``)
with :mod:`importlib`: ``rosidl_runtime_py`` has no PyPI wheel for Jazzy.
"""

from __future__ import annotations

import importlib
from collections.abc import Collection, Iterator
from functools import cache
from pathlib import Path
from typing import Any

from rosbags.rosbag2 import Reader, ReaderError

from .errors import BagError

__all__ = ['message_class', 'read_messages', 'read_raw', 'topic_counts', 'topic_types']


@cache
def message_class(msg_type: str) -> type:
    """The generated Python class of ``'pkg/msg/Name'`` (``'pkg/Name'`` accepted)."""
    parts = msg_type.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3:
        msg = f'not a ROS message type name: {msg_type!r} (expected "pkg/msg/Name")'
        raise BagError(msg)
    pkg, kind, name = parts
    try:
        module = importlib.import_module(f'{pkg}.{kind}')
        return getattr(module, name)  # type: ignore[no-any-return]
    except (ImportError, AttributeError) as exc:
        msg = f'cannot import message type {msg_type!r}: {exc} (is the {pkg} package installed?)'
        raise BagError(msg) from exc


def _open(bag_dir: str | Path) -> Reader:
    path = Path(bag_dir)
    if not path.exists():
        msg = f'bag {path} does not exist'
        raise BagError(msg)
    try:
        reader = Reader(path)
        reader.open()
    except ReaderError as exc:
        msg = (f'cannot open bag {path}: {exc} (a bag whose recorder was killed without '
               f'close() has no MCAP footer: run usv_bag_recover {path})')
        raise BagError(msg) from exc
    return reader


def read_raw(
    bag_dir: str | Path,
    topics: Collection[str] | None = None,
) -> Iterator[tuple[str, str, int, bytes]]:
    """Yield ``(topic, msg_type, t_ns, cdr_bytes)`` in timestamp order."""
    reader = _open(bag_dir)
    try:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        if not conns:
            return
        for conn, t_ns, data in reader.messages(connections=conns):
            yield conn.topic, conn.msgtype, t_ns, data
    finally:
        reader.close()


def read_messages(
    bag_dir: str | Path,
    topics: Collection[str] | None = None,
) -> Iterator[tuple[str, str, int, Any]]:
    """Yield ``(topic, msg_type, t_ns, rclpy_msg)`` in timestamp order.

    ``topics=None`` reads every topic. ``t_ns`` is the recorder's receive time [ns].
    """
    from rclpy.serialization import deserialize_message

    for topic, msg_type, t_ns, data in read_raw(bag_dir, topics):
        yield topic, msg_type, t_ns, deserialize_message(data, message_class(msg_type))


def topic_counts(bag_dir: str | Path) -> dict[str, int]:
    """Message count per topic, from the bag's index."""
    reader = _open(bag_dir)
    try:
        counts: dict[str, int] = {}
        for conn in reader.connections:
            counts[conn.topic] = counts.get(conn.topic, 0) + conn.msgcount
        return counts
    finally:
        reader.close()


def topic_types(bag_dir: str | Path) -> dict[str, str]:
    """Message type per topic (``'pkg/msg/Name'``)."""
    reader = _open(bag_dir)
    try:
        return {conn.topic: conn.msgtype for conn in reader.connections}
    finally:
        reader.close()
