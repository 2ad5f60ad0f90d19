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

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rclpy.executors import Executor
    from rclpy.node import Node

__all__ = ['spin_until_shutdown']


def spin_until_shutdown(node: Node, *, executor: Executor | None = None,
                        period_s: float = 0.1, done=None) -> bool:
    """Spin ``node`` until its context shuts down (or ``done`` is set); True if it ended by a
    shutdown/signal.

    Waits at most ``period_s`` [s wall] at a time instead of one blocking ``spin()``: rclpy
    7.1 can miss the wake-up of a blocking spin when SIGTERM lands while another thread is
    publishing, leaving the process hanging after the context is shut down. ``done`` is an
    optional ``threading.Event`` that ends the loop. Re-raises ``RCLError`` if the context is
    still valid (a real error).
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

    # rclpy's global executor (what rclpy.spin uses) unless one is given: an executor of our
    # own would be garbage-collected after a signal has shut the context down, and its
    # destructor then crashes rclpy 7.1 (SIGSEGV seen in the bag-on-signal test)
    if not node.context.ok():  # a signal during start-up: nothing to spin, a clean stop
        return True
    if executor is None:
        try:  # (the nodes create it right after rclpy.init, before a signal can land)
            executor = rclpy.get_global_executor()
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
