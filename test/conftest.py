"""Test fixtures: real rclpy in private contexts, one DDS domain per test run.

ROS_DOMAIN_ID is picked per pytest process (unless the caller set one), so
two test runs on one machine, or a test run beside ./launch.sh, never see
each other's topics. Discovery stays on this host.
"""
from __future__ import annotations

import os
import time

os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

import pytest  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402


@pytest.fixture
def ros_context():
    """A private rclpy Context for one test."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


@pytest.fixture
def executor(ros_context):
    ex = SingleThreadedExecutor(context=ros_context)
    yield ex
    for node in list(ex.get_nodes()):
        ex.remove_node(node)
        node.destroy_node()
    ex.shutdown()


def spin_until(executor, predicate, timeout: float = 30.0, step: float = 0.005) -> bool:
    """Spin until predicate() holds; False if `timeout` wall seconds pass first.

    The timeout is a safety net against a hung test, never the thing tested.
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        executor.spin_once(timeout_sec=step)
    return predicate()


@pytest.fixture
def spin(executor):
    """spin(predicate, timeout=30.0) -> bool, on this test's executor."""
    return lambda predicate, timeout=30.0: spin_until(executor, predicate, timeout)
