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


def spin_until_shutdown(node: Node, *, executor: Executor | None = None) -> bool:
    """Spin ``node`` until its context shuts down; True if it ended by a shutdown/signal.

    Re-raises ``RCLError`` if the context is still valid (a real error).
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

    try:
        if executor is None:
            rclpy.spin(node)
        else:
            executor.add_node(node)
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        return True
    except _rclpy.RCLError:
        if node.context.ok():
            raise
        return True
    return not node.context.ok()
