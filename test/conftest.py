"""Shared pytest setup: an isolated ROS 2 graph per test run (SPEC §2).

At configure time -- before any test can call ``rclpy.init`` -- this reserves a
``ROS_DOMAIN_ID`` with ``domain_coordinator.domain_id()`` (held for the whole
run, so concurrent pytest runs on this machine never share a domain; under pytest-xdist
every worker process reserves its own, as ``scripts/test.sh`` runs the suite) and sets
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and
``RMW_IMPLEMENTATION=rmw_fastrtps_cpp`` in ``os.environ``.

Fixtures:

* ``ros_env`` -- a copy of ``os.environ`` with those variables, for starting node
  subprocesses on the same graph (``subprocess.Popen(..., env=ros_env)``);
* ``ros_domain_id`` -- the reserved id (int);
* ``rclpy_context`` -- an initialised, private ``rclpy.context.Context``, shut
  down after the test (rclpy is imported only when this fixture is used).

Nothing here imports rclpy at collection time.
"""

from __future__ import annotations

import contextlib
import os
import random
from collections.abc import Iterator
from typing import Any

import pytest

ROS_ENV_KEYS = ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'RMW_IMPLEMENTATION')

_domain_stack = contextlib.ExitStack()


class _RandomStartSelector:
    """Domain ids 1..100 starting at a random one (the default always tries 1 first)."""

    def __init__(self) -> None:
        self._value = random.SystemRandom().randrange(100)

    def __call__(self) -> int:
        value = (self._value % 100) + 1
        self._value += 1
        return value


def pytest_configure(config: pytest.Config) -> None:
    from domain_coordinator import domain_id

    reserved = _domain_stack.enter_context(domain_id(_RandomStartSelector()))
    os.environ['ROS_DOMAIN_ID'] = str(reserved)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ['RMW_IMPLEMENTATION'] = 'rmw_fastrtps_cpp'
    config.stash[_DOMAIN_KEY] = reserved


#: fixtures that mean a test talks over DDS: it gets the ``dds`` marker without being told
DDS_FIXTURES = frozenset({'ros_env', 'rclpy_context', 'ros_domain_id'})


def pytest_collection_modifyitems(config: pytest.Config, items: list) -> None:
    for item in items:
        if DDS_FIXTURES.intersection(getattr(item, 'fixturenames', ())):
            item.add_marker(pytest.mark.dds)


def pytest_unconfigure(config: pytest.Config) -> None:
    _domain_stack.close()


def pytest_report_header(config: pytest.Config) -> str:
    return (f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')} "
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')} "
            f"RMW_IMPLEMENTATION={os.environ.get('RMW_IMPLEMENTATION')}")


_DOMAIN_KEY = pytest.StashKey[int]()


@pytest.fixture(scope='session')
def ros_domain_id(pytestconfig: pytest.Config) -> int:
    return pytestconfig.stash[_DOMAIN_KEY]


@pytest.fixture(scope='session')
def ros_env(ros_domain_id: int) -> dict[str, str]:
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(ros_domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['RMW_IMPLEMENTATION'] = 'rmw_fastrtps_cpp'
    env.setdefault('PYTHONUNBUFFERED', '1')
    return env


@pytest.fixture
def rclpy_context(ros_env: dict[str, str]) -> Iterator[Any]:
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        if context.ok():
            rclpy.shutdown(context=context)
