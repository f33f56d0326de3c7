"""The main() every node shares: --help, rclpy init, spin, Jazzy shutdown idiom.

Stop signals: SIGINT and SIGTERM only set a flag that the spin loop checks
between callbacks (rclpy's own signal handlers are not installed). Python's
default SIGINT handling raises KeyboardInterrupt wherever the main thread
happens to be, also inside a callback halfway through a bag writer's chunk:
the recorder then wrote a summary that counted messages its chunks did not
hold (1 bag in 20 Ctrl-Cs, bench/faults.py sigint). Once the loop has ended,
further stop signals are ignored while the node is destroyed.

Scheduling: CMSOCCER_SCHED=fifo:P (launch.sh --sched rt) puts every thread of
the process at SCHED_FIFO P once the node is constructed, not at the start:
imports at that priority starved every ordinary process (launch.sh's Ctrl-C
handling included) on a slow machine.

Executor: rclpy's EventsExecutor (C++, no wait set rebuilt in Python at every
wake-up). Measured on the full graph in real time (bench/latency.py, A/B):
CPU of all nodes 126-137 % -> 99-109 % of a core (a 200 Hz timer alone:
7 % -> 1 %), end to end p50 149 ms and 1.5 s (the sim fell behind real time)
-> 14 ms, at a load average of 10 to 15. It passes no message info (a
callback taking (msg, info) raises SystemError in spin_once, rclpy 7.1): a
node whose `needs_message_info` is true gets the SingleThreadedExecutor
(the bag recorder, for the source timestamps); CMSOCCER_EXECUTOR=single
selects it for every node.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import threading

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from cmsoccer_msgs_py.params import log_unknown_overrides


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
    stop = _StopSignals()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO if stop.installed else None)
    node = None
    try:
        node = node_factory(ns) if extra_args is not None else node_factory()
        log_unknown_overrides(node)  # a misspelt -p name: say so, and run on with the defaults
        _apply_sched(prog)
        done = getattr(node, "done", None)
        single = os.environ.get("CMSOCCER_EXECUTOR") == "single" or getattr(node, "needs_message_info", False)
        executor = SingleThreadedExecutor() if single else EventsExecutor()
        executor.add_node(node)
        # spin_once with a timeout, not spin(): a stop signal only sets a flag (and under
        # rclpy/Fast DDS a signal's wake-up was sometimes lost: an idle node hung on 1 SIGINT
        # in 72); a bounded wait re-checks it 10 times a second.
        while rclpy.ok() and stop.signum is None and not (done is not None and done.done()):
            executor.spin_once(timeout_sec=0.1)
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


def _apply_sched(prog: str) -> None:
    """CMSOCCER_SCHED=fifo:P (launch.sh --sched rt): every thread of this process to SCHED_FIFO P
    (threads started later inherit it), once the node is constructed. Set at the process's start
    instead, the imports ran at that priority (seconds of CPU per node on a slow machine) and
    starved every ordinary process, launch.sh's Ctrl-C handling included. Unset or empty: nothing."""
    spec = os.environ.get("CMSOCCER_SCHED", "")
    if not spec:
        return
    try:
        kind, _, value = spec.partition(":")
        if kind != "fifo":
            raise ValueError(f"unknown policy {kind!r} (only fifo:P)")
        param = os.sched_param(int(value))
        for tid in os.listdir("/proc/self/task"):
            os.sched_setscheduler(int(tid), os.SCHED_FIFO, param)
    except (OSError, ValueError) as e:
        print(f"[{prog}] CMSOCCER_SCHED={spec} not applied, running at the ordinary priority: {e}",
              file=sys.stderr)


class _StopSignals:
    """SIGINT / SIGTERM -> `signum` (checked by the spin loop); only in the main thread."""

    def __init__(self):
        self.signum: int | None = None
        self.installed = threading.current_thread() is threading.main_thread()
        if self.installed:
            for sig in (signal.SIGINT, signal.SIGTERM):
                signal.signal(sig, self._on_signal)

    def _on_signal(self, signum, frame) -> None:
        self.signum = signum


def _ignore_stop_signals() -> None:
    """From here on a further Ctrl-C / SIGTERM is ignored: nothing may cut destroy_node short (a
    recorder's bag without its summary; seen when a stop signal came twice, or in start-up before
    the handlers above). SIGKILL still works, and launch.sh sends it to a node not stopped within 5 s."""
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
