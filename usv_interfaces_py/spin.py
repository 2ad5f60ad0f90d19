"""Spin a node until SIGINT/SIGTERM, the way the nodes here shut down (see recording.py).

rclpy 7.1 (Jazzy) handles SIGINT and SIGTERM itself once ``rclpy.init()`` has
run: it shuts the context down and ``spin`` raises ``ExternalShutdownException``
(``KeyboardInterrupt`` if the signal lands in Python code). If the signal lands
while the executor is building its wait set, ``spin`` raises ``RCLError``
("the given context is not valid") instead -- a known shutdown race
(ros2/rclpy#1166, ros2/ros2cli#854). :func:`spin_until_shutdown` treats all
three as a normal shutdown, so the caller's ``finally`` (``recorder.close()``)
runs and the exit code is 0.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rclpy.executors import Executor
    from rclpy.node import Node

__all__ = ['node_executor', 'spin_until_shutdown']

_EXECUTOR: Executor | None = None  # the process's executor (node_executor)


def node_executor() -> Executor:
    """The process's executor for its node, made once (call it right after ``rclpy.init``,
    while the context is valid): rclpy's C++ ``EventsExecutor`` (``rclpy.experimental``) where
    this rclpy has it, else rclpy's global ``SingleThreadedExecutor``. Kept for the life of the
    process and shut down with the context, as rclpy keeps its global executor: one made per
    spin would be garbage-collected after a signal has shut the context down, and that
    crashes rclpy 7.1 (SIGSEGV seen in the bag-on-signal test). A message costs a raw
    subscription about 40 us of CPU under the EventsExecutor and 206 us under the
    SingleThreadedExecutor (``bench/bench_executor.py``); the planner takes four per 10 Hz
    tick of the simulator's clock."""
    global _EXECUTOR
    import rclpy
    if _EXECUTOR is not None:
        return _EXECUTOR
    try:
        from rclpy.experimental.events_executor import EventsExecutor
    except ImportError:  # an rclpy without it
        return rclpy.get_global_executor()
    from rclpy.utilities import get_default_context
    context = get_default_context()
    executor = EventsExecutor(context=context)

    def reset() -> None:
        global _EXECUTOR
        executor.shutdown()
        _EXECUTOR = None

    context.on_shutdown(reset)
    _EXECUTOR = executor
    return executor


def spin_until_shutdown(node: Node, *, executor: Executor | None = None,
                        period_s: float = 0.1, done: threading.Event | None = None) -> bool:
    """Spin ``node`` until its context shuts down (or ``done`` is set); True if it ended by a
    shutdown/signal.

    Waits at most ``period_s`` [s wall] at a time instead of one blocking ``spin()``: rclpy
    7.1 can miss the wake-up of a blocking spin when SIGTERM lands while another thread is
    publishing, leaving the process hanging after the context is shut down. ``done`` is an
    optional ``threading.Event`` that ends the loop. Re-raises ``RCLError`` if the context is
    still valid (a real error).
    """
    from rclpy.executors import ExternalShutdownException
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

    # the process's executor (node_executor) unless one is given
    if not node.context.ok():  # a signal during start-up: nothing to spin, a clean stop
        return True
    if executor is None:
        try:  # (the nodes create it right after rclpy.init, before a signal can land)
            executor = node_executor()
        except _rclpy.RCLError:
            if node.context.ok():
                raise
            return True
    executor.add_node(node)
    try:
        while node.context.ok() and not (done is not None and done.is_set()):
            executor.spin_once(timeout_sec=period_s)
    except (KeyboardInterrupt, ExternalShutdownException):
        return True
    except _rclpy.RCLError:
        if node.context.ok():
            raise
        return True
    finally:
        if node.context.ok():
            executor.remove_node(node)
    return not node.context.ok()
