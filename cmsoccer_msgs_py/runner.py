"""The main() every node shares: --help, rclpy init, spin, Jazzy shutdown idiom."""
from __future__ import annotations

import argparse
import signal
import sys
import threading

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.utilities import remove_ros_args


def parse_help(prog: str, description: str, params, argv=None, extra_args=None):
    """Handle --help (and reject stray arguments) before ROS starts.

    extra_args: optional callback(parser) adding the node's own command-line
    arguments (e.g. a positional bag file); returns the parsed namespace.
    """
    argv = list(sys.argv if argv is None else argv)
    epilog = "parameters (-p name:=value, or --params-file config/<node>.yaml):\n" + "\n".join(
        f"  {p.name} (default {p.default!r}{_range(p)}): {p.description}" for p in params)
    ap = argparse.ArgumentParser(prog=prog, description=description, epilog=epilog,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    if extra_args is not None:
        extra_args(ap)
    return ap.parse_args(remove_ros_args(argv)[1:])


def _range(p) -> str:
    if p.choices:
        return "; one of " + "|".join(p.choices)
    if p.min is not None:
        return f"; {p.min}..{p.max}"
    return ""


def run(node_factory, prog: str, description: str, params, args=None, extra_args=None) -> int:
    """Create the node, spin until Ctrl-C / SIGTERM / the node's own `done`, shut down cleanly.

    With extra_args (see parse_help), node_factory is called with the parsed
    namespace. The node's destroy_node runs on every way out (bag files are
    finalised there).
    """
    ns = parse_help(prog, description, params, args, extra_args)
    rclpy.init(args=args)
    node = None
    try:
        node = node_factory(ns) if extra_args is not None else node_factory()
        done = getattr(node, "done", None)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        # spin_once with a timeout, not spin(): under rclpy/Fast DDS the wake-up
        # on a signal is sometimes lost (an idle node hung on 1 SIGINT in 72);
        # a bounded wait re-checks rclpy.ok() at least 4 times a second.
        while rclpy.ok() and not (done is not None and done.done()):
            executor.spin_once(timeout_sec=0.25)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as e:  # a bad parameter at start-up: one clear line, exit non-zero
        print(f"[{prog}] error: {e}", file=sys.stderr)
        return 2
    except Exception:
        if rclpy.ok():
            raise
        # Ctrl-C / SIGTERM while the node was starting: rcl calls on the shut-down context fail.
    finally:
        _ignore_stop_signals()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _ignore_stop_signals() -> None:
    """From here on a further Ctrl-C / SIGTERM is ignored: one raised inside destroy_node would cut it
    short (a recorder's bag without its summary; seen when a stop signal came twice). SIGKILL still works,
    and launch.sh sends it to a node that has not stopped within 5 s."""
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
