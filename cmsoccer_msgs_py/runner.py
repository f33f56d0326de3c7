"""The main() every node shares: --help, rclpy init, spin, Jazzy shutdown idiom."""
from __future__ import annotations

import argparse
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.utilities import remove_ros_args


def parse_help(prog: str, description: str, params, argv=None) -> None:
    """Handle --help (and reject stray arguments) before ROS starts."""
    argv = list(sys.argv if argv is None else argv)
    epilog = "parameters (-p name:=value, or --params-file config/<node>.yaml):\n" + "\n".join(
        f"  {p.name} (default {p.default!r}{_range(p)}): {p.description}" for p in params)
    ap = argparse.ArgumentParser(prog=prog, description=description, epilog=epilog,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.parse_args(remove_ros_args(argv)[1:])


def _range(p) -> str:
    if p.choices:
        return "; one of " + "|".join(p.choices)
    if p.min is not None:
        return f"; {p.min}..{p.max}"
    return ""


def run(node_factory, prog: str, description: str, params, args=None) -> int:
    """Create the node, spin until Ctrl-C / SIGTERM / the node's own `done`, shut down cleanly."""
    parse_help(prog, description, params, args)
    rclpy.init(args=args)
    node = None
    try:
        node = node_factory()
        done = getattr(node, "done", None)
        if done is not None:
            rclpy.spin_until_future_complete(node, done)
        else:
            rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as e:  # a bad parameter at start-up: one clear line, exit non-zero
        print(f"[{prog}] error: {e}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
