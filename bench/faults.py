"""Fault scenarios on the whole graph as separate processes (./launch.sh), each judged and tabled.

    python bench/faults.py controller [--trials 4] [--down 2]   # SIGKILL a motion_controller, restart it
    python bench/faults.py vision [--trials 2] [--down 2]       # SIGKILL the vision_tracker, restart it
    python bench/faults.py sigint [--n 20] [--seed 1]           # Ctrl-C launch.sh at seeded random moments
    python bench/faults.py soak [--minutes 30]                  # lockstep soak: deaths and RSS growth per node
    python bench/faults.py all                                  # controller, vision, sigint (not the soak)

controller / vision: ./launch.sh --clock realtime --keep-going; a probe in this
process decodes /radio/tx (cmsoccer_msgs_py.radio) and keeps every cmd_vel,
/vision/yellow and /sim/truth/yellow with its arrival time. The victim gets
SIGKILL (no clean-up, no DDS goodbye); the stop is the first radio packet that
commands its robot (0, 0). Reported: the watchdog latency in sim time (stop
packet stamp minus the victim's last command / the last camera frame vision
published; the contract: <= 0.1 s, and <= motion_controller's vision_timeout
0.2 s), kill -> stop packet at the probe in wall time, kill -> robot at rest in
/sim/truth, whether the others' commands were ever replaced by a stop, and after
the restart (the node's own command line from the run folder's <node>.cmd, at
the scheduling policy and priority the killed process had) the time to its
first command and to play again.

sigint: ./launch.sh --clock realtime, recorded, SIGINT to its process group
(what Ctrl-C in a terminal does) at seeded random moments, half in the first
6 s (start-up: imports, discovery, the sim's first frame after 5 to 7 s) and
half in the 8 s after; the phase each run was really in is read afterwards
from its bag (none yet / open without a frame / frames recorded). Every run
must exit 0 within 15 s with no process of its session left and no node that
launch.sh had to SIGKILL, and every bag it wrote must open whole: the summary (statistics) reads, the indexed read and a
CRC-checked linear read both give statistics.message_count messages.

soak: ./launch.sh --clock lockstep --duration <minutes> (recorded unless
--no-record); VmRSS of every node process from /proc/<pid>/status every
--sample wall seconds. Pass: no node dies (every pid alive at every sample and
launch.sh exits 0) and each node's RSS grows less than 10 % from the end of
the warm-up (median of the samples in the 10 sim s after --warmup) to the end
(median of the last three samples). Writes docs/img/bench_faults_soak.png.

Every process started here runs in its own session; all of them are stopped
(SIGINT, then SIGKILL for anything left in those sessions) on every way out.
Run folders and bags go to a temporary folder, removed unless --keep or a
scenario failed. Exit status 1 if any check failed.
"""
from __future__ import annotations

import argparse
import os
import random
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from common import IMG, ROOT, progress, pyplot, table  # noqa: I001  (sets ROS_DOMAIN_ID first)

import rclpy
from geometry_msgs.msg import PoseArray, TwistStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import UInt8MultiArray

from cmsoccer_control.motion import wheels_from_twist
from cmsoccer_control.radio_link import sanitize_wheels
from cmsoccer_msgs_py import convert, radio, topics
from cmsoccer_sim.match_stats import at_rest_from

NS = convert.NS
WATCHDOG = 0.1          # radio_bridge `watchdog`, s (config/radio_bridge.yaml)
VISION_TIMEOUT = 0.2    # motion_controller `vision_timeout`, s
STALE = WATCHDOG - 0.05  # the bridge's staleness limit: watchdog - 1/rate
MOVING = 0.05           # a wheel command faster than this (m/s) counts as driving
WHEEL_BASE = 0.10


# --- processes ----------------------------------------------------------------------------------
def session_pids(sid: int) -> list[int]:
    """Every live process in session `sid` (a session id stays reserved while any member lives)."""
    out = []
    for e in os.listdir("/proc"):
        if not e.isdigit():
            continue
        try:
            with open(f"/proc/{e}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":
            out.append(int(e))
    return out


class Procs:
    """Processes this script started, each the leader of its own session."""

    def __init__(self):
        self.sessions: list[subprocess.Popen] = []

    def spawn(self, argv, log=None, **kw) -> subprocess.Popen:
        out = open(log, "w") if log else subprocess.PIPE
        p = subprocess.Popen(argv, cwd=ROOT, stdout=out, stderr=subprocess.STDOUT, text=True,
                             start_new_session=True, **kw)
        self.sessions.append(p)
        return p

    def leftovers(self, p: subprocess.Popen) -> list[int]:
        return session_pids(p.pid)

    def stop(self, p: subprocess.Popen, grace: float = 8.0) -> None:
        """SIGINT the session leader's process group, wait, then SIGKILL everything left in its session."""
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
            try:
                p.wait(timeout=grace)
            except subprocess.TimeoutExpired:
                pass
        self.kill_session(p)

    def kill_session(self, p: subprocess.Popen) -> None:
        for pid in session_pids(p.pid):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if p.poll() is None:
            p.kill()
        p.wait()

    def stop_all(self) -> None:
        for p in reversed(self.sessions):
            self.stop(p, grace=3.0)


class Launch:
    """./launch.sh in its own session; its output is read by a thread and parsed."""

    def __init__(self, procs: Procs, args: list[str]):
        self.procs, self.lines = procs, []
        self.t0 = time.monotonic()
        self.p = procs.spawn([str(ROOT / "launch.sh")] + args)
        self.pids: dict[str, int] = {}
        self.run: Path | None = None
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.p.stdout:
            self.lines.append(line)
            m = re.search(r"started (\S+) \(pid (\d+)", line)
            if m:
                self.pids[m.group(1)] = int(m.group(2))
            m = re.search(r"run folder (\S+)", line)
            if m:
                self.run = Path(m.group(1))

    def command(self, name: str) -> list[str]:
        """The node's command line as launch.sh started it, with this venv's python."""
        argv = (self.run / f"{name}.cmd").read_text().split("\0")[:-1]
        return [sys.executable if argv[0] == "python" else argv[0]] + argv[1:]

    def output(self) -> str:
        return "".join(self.lines)


def scheduling(pid: int) -> tuple[int, int, int]:
    """(policy, real-time priority, nice) of a running process, to start its replacement the same way."""
    return os.sched_getscheduler(pid), os.sched_getparam(pid).sched_priority, os.getpriority(os.PRIO_PROCESS, pid)


def restart(procs, launch, name, log, sched: tuple[int, int, int]):
    """Start `name` again with launch.sh's command line and the scheduling the killed process had
    (faulthandler on: see `stuck`): SCHED_FIFO as launch.sh gives it (CMSOCCER_SCHED, taken by the
    node once constructed), a nice value at once. A replacement at the ordinary priority under
    SCHED_FIFO neighbours is starved: its commands came late, and those of robots restarted in
    earlier trials were then replaced by the watchdog's stops."""
    policy, priority, nice = sched
    env = dict(os.environ, PYTHONFAULTHANDLER="1", CMSOCCER_SCHED="")
    if policy in (os.SCHED_FIFO, os.SCHED_RR):
        env["CMSOCCER_SCHED"] = f"fifo:{priority}"
    p = procs.spawn(launch.command(name), log, env=env)
    if nice:
        try:
            os.setpriority(os.PRIO_PROCESS, p.pid, nice)
        except OSError as e:
            progress(f"{name} restarted at nice 0: {e}")
    return p


def stuck(p: subprocess.Popen, log: Path, what: str) -> None:
    """A restarted node that never answered: SIGABRT makes faulthandler write every thread's stack to its log."""
    progress(f"{what}: nothing from pid {p.pid} within 30 s; its stacks (SIGABRT) go to {log}")
    if p.poll() is None:
        os.kill(p.pid, signal.SIGABRT)
        try:
            p.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            pass


def wait_for(pred, timeout: float, step: float = 0.05) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(step)
    return pred()


# --- the probe ----------------------------------------------------------------------------------
class Probe(Node):
    """Everything the fault scenarios judge, each message with its arrival (CLOCK_MONOTONIC)."""

    def __init__(self, truth=True, radio_tx=True):
        super().__init__("fault_probe")
        self.packets: list[tuple[float, radio.RadioPacket]] = []
        self.cmds = {i: [] for i in range(5)}   # robot -> [(arrival, stamp_ns, v_l, v_r)]
        self.by_stamp = {i: {} for i in range(5)}  # robot -> stamp_ns -> (v_l, v_r), as the bridge computes them
        self.frames: list[tuple[float, int]] = []
        self.truth: list[tuple[int, np.ndarray]] = []
        self.game: dict = {}
        self.phases: list[tuple[float, str]] = []   # (arrival, referee phase) at each change
        self.zero = None
        self.rtf = 1.0
        if radio_tx:
            self.create_subscription(UInt8MultiArray, topics.RADIO_TX.name, self.on_radio, topics.RADIO_TX.qos)
            for i in range(5):
                t = topics.robot_cmd_vel("yellow", i)
                self.create_subscription(TwistStamped, t.name, lambda m, i=i: self.on_cmd(i, m), t.qos)
            v = topics.vision_team("yellow")
            self.create_subscription(PoseArray, v.name, self.on_frame, v.qos)
        if truth:
            t = topics.truth_team("yellow")
            self.create_subscription(PoseArray, t.name, self.on_truth, t.qos)
        self.create_subscription(topics.GAME_STATE.type, topics.GAME_STATE.name, self.on_game, topics.GAME_STATE.qos)

    def on_radio(self, msg):
        pkt, _ = radio.decode(bytes(msg.data))
        if pkt is not None:
            self.packets.append((time.monotonic(), pkt))

    def on_cmd(self, i, msg):
        vl, vr, _ = sanitize_wheels(*wheels_from_twist(msg.twist.linear.x, msg.twist.angular.z, WHEEL_BASE), 1.0)
        ns = convert.ns_from_stamp(msg.header.stamp)
        self.cmds[i].append((time.monotonic(), ns, vl, vr))
        self.by_stamp[i][ns] = (vl, vr)

    def on_frame(self, msg):
        self.frames.append((time.monotonic(), convert.ns_from_stamp(msg.header.stamp)))

    def on_truth(self, msg):
        poses = convert.poses_from_array(msg)
        self.truth.append((convert.ns_from_stamp(msg.header.stamp), np.array([(q.x, q.y, q.phi) for q in poses])))

    def on_game(self, msg):
        self.game = convert.diagnostic_values(msg)
        if not self.phases or self.phases[-1][1] != self.game.get("phase"):
            self.phases.append((time.monotonic(), self.game.get("phase")))
        if "monotonic_at_sim_zero" in self.game:
            self.zero, self.rtf = float(self.game["monotonic_at_sim_zero"]), float(self.game["real_time_factor"])

    # --- queries (the lists only grow; slices are snapshots) ---
    def sim_ns_at(self, t_mono: float) -> int:
        return round((t_mono - self.zero) * self.rtf * NS)

    def sim_time(self) -> float:
        return float(self.game.get("sim_time", -1.0))

    def full(self, after_ns=-1, before_ns=None):
        return [(t, p) for t, p in list(self.packets) if not p.ack_only and p.stamp_ns > after_ns
                and (before_ns is None or p.stamp_ns < before_ns)]

    def own(self, pkt, i) -> bool:
        """Robot i's command in pkt is one its controller sent for a frame at most STALE older (no stop forced)."""
        c = pkt.commands[i]
        frame = NS / 30.0
        for k in range(round(STALE * 30) + 1):   # the frames in [stamp - STALE, stamp]
            want = pkt.stamp_ns - k * frame
            for s in (int(want) - 1, int(want), int(want) + 1):
                v = self.by_stamp[i].get(s)
                if v is not None and abs(c.v_left - v[0]) < 2e-3 and abs(c.v_right - v[1]) < 2e-3:
                    return True
        return False

    def at_rest_by(self, robot, t0_ns, t1_ns, window_ns=NS // 10, tol=0.002, tol_phi=0.02):
        """First truth stamp in [t0, t1] from which the robot is at rest (match_stats.at_rest_from)."""
        return at_rest_from(self.truth, robot, t0_ns, t1_ns, window_ns, tol, tol_phi)

    def lag_ms(self, t0: float, t1: float) -> tuple[float, float]:
        """Median and p95 of (arrival - exposure) of the radio packets that arrived in [t0, t1] (wall), ms."""
        lag = [(t - (self.zero + p.stamp_ns / NS / self.rtf)) * 1e3 for t, p in list(self.packets) if t0 <= t <= t1]
        return (float(np.median(lag)), float(np.percentile(lag, 95))) if lag else (float("nan"),) * 2

    def _arrived(self, t0: float, t1: float):
        """(arrival, packet) of the full packets that arrived in [t0, t1] (wall)."""
        return [(t, p) for t, p in list(self.packets) if t0 <= t <= t1 and not p.ack_only]

    def replaced_events(self, t0: float, t1: float, robots) -> list[str]:
        """Each command of `robots` replaced in the full packets that arrived in [t0, t1], as
        "robot@ms after t0 (its command for that frame came N ms after the packet, or never)":
        a late controller shows as a positive N, a packet sent before the command was due as none."""
        out = []
        for t, p in self._arrived(t0, t1):
            for i in robots:
                if self.own(p, i):
                    continue
                came = [a for a, ns, *_ in list(self.cmds[i]) if abs(ns - p.stamp_ns) <= 1]
                late = f"{(came[0] - t) * 1e3:+.0f} ms" if came else "never"
                out.append(f"{i}@{(t - t0) * 1e3:.0f} ms (its command {late})")
        return out

    def replaced(self, t0: float, t1: float, robots) -> tuple[int, int]:
        """(commands of `robots` in the full packets that arrived in [t0, t1] that were not their own, all)."""
        pk = [p for _, p in self._arrived(t0, t1)]
        return sum(not self.own(p, i) for p in pk for i in robots), len(pk) * len(robots)


def speed(c) -> float:
    return max(abs(c.v_left), abs(c.v_right))


class Spinner:
    """rclpy in this process (no signal handlers: Ctrl-C stays a KeyboardInterrupt) spinning a thread."""

    def __init__(self, **probe_kw):
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        self.probe = Probe(**probe_kw)
        self.ex = SingleThreadedExecutor()
        self.ex.add_node(self.probe)
        self.running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while self.running and rclpy.ok():
            self.ex.spin_once(timeout_sec=0.05)

    def close(self):
        self.running = False
        self.thread.join(timeout=2.0)
        self.ex.remove_node(self.probe)
        self.probe.destroy_node()
        rclpy.try_shutdown()


def check(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def ms(x) -> str:
    return "-" if x is None else f"{x * 1e3:.0f}"


def plot_trial(probe, tr, path, title):
    """Commanded wheel speed (radio) and truth speed of every robot around one kill and restart."""
    plt = pyplot()
    t0 = tr["s_kill"]
    span = (t0 - 2 * NS, tr["s_back"] + 2 * NS if tr["s_back"] else t0 + 8 * NS)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    pk = [(probe.sim_ns_at(t), p) for t, p in list(probe.packets) if not p.ack_only]
    pk = [(s, p) for s, p in pk if span[0] <= s <= span[1]]
    tr_ = [(s, q) for s, q in list(probe.truth) if span[0] <= s <= span[1]]
    for i in range(5):
        bold = i in tr["robots"]
        kw = dict(lw=1.8 if bold else 0.7, alpha=1.0 if bold else 0.5, label=f"robot {i}", color=f"C{i}")
        ax1.plot([(s - t0) / NS for s, _ in pk], [speed(p.commands[i]) for _, p in pk], **kw)
        if len(tr_) > 1:
            ts = np.array([s for s, _ in tr_])
            xy = np.array([q[i, :2] for _, q in tr_])
            v = np.linalg.norm(np.diff(xy, axis=0), axis=1) / (np.diff(ts) / NS)
            ax2.plot((ts[1:] - t0) / NS, v, **kw)
    marks = [(t0, "SIGKILL", "red"), (tr["s_stop"], "stop packet", "orange"),
             (tr["s_restart"], "restart", "green"), (tr["s_back"], "driving again", "blue")]
    for ax in (ax1, ax2):
        for x, lab, c in marks:
            if x is not None:
                ax.axvline((x - t0) / NS, color=c, ls="--", lw=1)
                if ax is ax1:
                    ax.text((x - t0) / NS, 0.97, lab, color=c, fontsize=7, rotation=90, va="top", ha="right",
                            transform=ax.get_xaxis_transform())
    ax1.set_ylabel("radio: max |wheel|, m/s")
    ax2.set_ylabel("truth speed, m/s")
    ax2.set_xlabel("sim time after the SIGKILL, s (radio packets at their arrival here)")
    ax1.set_ylim(-0.05, 1.1)
    ax2.set_ylim(-0.05, 1.1)
    ax1.legend(fontsize=7, ncol=5, loc="upper right")
    ax1.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    progress(f"wrote {path}")


# --- scenario 1: a motion controller killed -------------------------------------------------------
def start_realtime_graph(procs, tmp, extra=()):
    launch = Launch(procs, ["--clock", "realtime", "--duration", "0", "--keep-going", "--no-record",
                            "--logs", str(tmp / "runs"), *extra])
    sp = Spinner()
    probe = sp.probe
    progress("waiting for the graph to play (3 sim s)")
    if not wait_for(lambda: probe.zero is not None and probe.sim_time() >= 3.0 and probe.full(), 60.0):
        raise RuntimeError(f"the graph did not start:\n{launch.output()[-2000:]}")
    return launch, sp


def running_for(probe, seconds: float) -> bool:
    """The referee's phase has been `running` for `seconds` of wall time (no goal or kickoff meanwhile)."""
    return bool(probe.phases) and probe.phases[-1][1] == "running" and \
        time.monotonic() - probe.phases[-1][0] >= seconds


def pick_moving(probe, candidates, timeout=20.0):
    """A robot among candidates whose latest command drives it, in open play (waits for one)."""
    found = []

    def pred():
        if not running_for(probe, 1.0):
            return False
        last = next((p for _, p in reversed(probe.packets[-3:]) if not p.ack_only), None)
        if last is None:
            return False
        found[:] = [i for i in candidates if speed(last.commands[i]) > MOVING]
        return bool(found)

    wait_for(pred, timeout, 0.01)
    return found[0] if found else None


def pct(n, total) -> str:
    return f"{n} of {total}" if total else "-"


def load() -> str:
    return "load average " + " ".join(f"{x:.1f}" for x in os.getloadavg())


def controller_trials(procs, tmp, a):
    launch, sp = start_realtime_graph(procs, tmp)
    probe = sp.probe
    rows, ok_all = [], True
    restarted: dict[int, subprocess.Popen] = {}
    load0 = load()
    trials = []
    try:
        time.sleep(a.down)   # a healthy baseline before the first kill
        for k in range(a.trials):
            prefer = [1 + (k + j) % 4 for j in range(4)]   # cycle through the field players
            victim = pick_moving(probe, prefer)
            if victim is None:
                progress(f"trial {k + 1}: no field player drives; killing robot {prefer[0]} anyway")
                victim = prefer[0]
            others = [i for i in range(5) if i != victim]
            name = f"motion_controller_{victim}"
            pid = restarted[victim].pid if victim in restarted else launch.pids[name]
            sched = scheduling(pid)
            t_kill = time.monotonic()
            os.kill(pid, signal.SIGKILL)
            s_kill = probe.sim_ns_at(t_kill)
            progress(f"trial {k + 1}: SIGKILL {name} (pid {pid}) at sim {s_kill / NS:.2f} s")
            time.sleep(a.down)
            t_last = max(s for t, s, _, _ in list(probe.cmds[victim]) if t <= t_kill + a.down)
            down = probe.full(after_ns=t_last)
            stop = next(((t, p) for t, p in down if speed(p.commands[victim]) == 0.0), None)
            stays = stop is not None and all(speed(p.commands[victim]) == 0.0 for t, p in down if t >= stop[0])
            rest = probe.at_rest_by(victim, s_kill, s_kill + 2 * NS)
            base = probe.replaced(t_kill - a.down, t_kill, others)
            t_now = time.monotonic()
            during = probe.replaced(t_kill, t_now, others)
            for when, t0, t1 in (("before the kill", t_kill - a.down, t_kill), ("while down", t_kill, t_now)):
                events = probe.replaced_events(t0, t1, others)
                if events:
                    progress(f"trial {k + 1}: others' commands replaced {when}: " + ", ".join(events))
            lag = probe.lag_ms(t_kill - a.down, t_now)

            t_restart = time.monotonic()
            s_restart = probe.sim_ns_at(t_restart)
            log = launch.run / f"{name}.restart{k + 1}.log"
            restarted[victim] = restart(procs, launch, name, log, sched)
            progress(f"trial {k + 1}: restarted {name} (pid {restarted[victim].pid})")
            wait_for(lambda: any(t > t_restart for t, *_ in probe.cmds[victim][-3:]), 30.0, 0.01)
            t_first = next((t for t, *_ in list(probe.cmds[victim]) if t > t_restart), None)
            if t_first is None:
                stuck(restarted[victim], log, f"trial {k + 1}")

            def resumed():
                return next(((t, p) for t, p in probe.full(after_ns=s_restart)
                             if probe.own(p, victim) and speed(p.commands[victim]) > MOVING), None)
            wait_for(lambda: resumed() is not None, 30.0, 0.05)
            back = resumed()
            time.sleep(a.down)
            after = probe.replaced(back[0], time.monotonic(), [victim]) if back else (0, 0)

            wd = (stop[1].stamp_ns - t_last) / NS if stop else None
            ok_victim = stop is not None and wd <= WATCHDOG and stays and back is not None
            ok_others = during[0] == 0
            ok_all &= ok_victim and ok_others
            rows.append([k + 1, victim, ms(wd), ms(stop[0] - t_kill if stop else None),
                         ms((rest - s_kill) / NS if rest is not None else None), "yes" if stays else "NO",
                         ms(t_first - t_restart if t_first else None), ms(back[0] - t_restart if back else None),
                         pct(*after), check(ok_victim), pct(*during), pct(*base), check(ok_others),
                         f"{lag[0]:.0f} / {lag[1]:.0f}"])
            trials.append(dict(s_kill=s_kill, s_stop=probe.sim_ns_at(stop[0]) if stop else None,
                               s_restart=s_restart, s_back=probe.sim_ns_at(back[0]) if back else None,
                               robots=[victim]))
            progress(f"trial {k + 1}: watchdog {ms(wd)} ms sim, kill->stop {ms(stop[0] - t_kill if stop else None)} ms "
                     f"wall, others' commands replaced {pct(*during)} (baseline {pct(*base)}): "
                     f"{check(ok_victim)} / {check(ok_others)}")
        overruns = probe.game.get("realtime_overruns", "?")
    finally:
        procs.stop(launch.p)
        for p in restarted.values():
            procs.stop(p)
        sp.close()
    print(f"\nA motion controller SIGKILLed in a real-time match (launch.sh --keep-going), then restarted "
          f"from its own command line; {a.down:g} s down; {load0} at the start, {load()} at the end; "
          f"sim realtime overruns {overruns}\n")
    print(table(["trial", "robot", "watchdog: stop stamp - last cmd stamp, sim ms", "kill -> stop packet, wall ms",
                 "kill -> at rest (truth), sim ms", "stays stopped", "restart -> first cmd_vel at the probe, wall ms",
                 "restart -> driving again, wall ms", "its commands replaced after", "victim",
                 "others' commands replaced while down", "same, healthy baseline", "others",
                 "packet lag after exposure p50 / p95, ms"], rows))
    if trials:
        plot_trial(probe, trials[0], IMG / "bench_faults_controller.png",
                   f"motion_controller_{trials[0]['robots'][0]} SIGKILLed in a real-time match, then restarted")
    return ok_all


# --- scenario 2: the vision tracker killed --------------------------------------------------------
def vision_trials(procs, tmp, a):
    launch, sp = start_realtime_graph(procs, tmp)
    probe = sp.probe
    rows, ok_all = [], True
    restarted = None
    load0 = load()
    trials = []
    try:
        time.sleep(a.down)
        for k in range(a.trials):
            pick_moving(probe, range(5))
            last_pkt = probe.full()[-1][1]
            moving = [c.robot_id for c in last_pkt.commands if speed(c) > MOVING]
            pid = restarted.pid if restarted else launch.pids["vision_tracker"]
            sched = scheduling(pid)
            t_kill = time.monotonic()
            os.kill(pid, signal.SIGKILL)
            s_kill = probe.sim_ns_at(t_kill)
            progress(f"trial {k + 1}: SIGKILL vision_tracker (pid {pid}) at sim {s_kill / NS:.2f} s, "
                     f"robots driving: {moving}")
            time.sleep(a.down)
            t_last = max(s for t, s in list(probe.frames) if t <= t_kill + a.down)
            down = [(t, p) for t, p in list(probe.packets) if p.stamp_ns > t_last and not p.ack_only]
            stop = next(((t, p) for t, p in down if all(speed(c) == 0.0 for c in p.commands)), None)
            stays = stop is not None and all(all(speed(c) == 0.0 for c in p.commands) for t, p in down if t >= stop[0])
            rests = [probe.at_rest_by(i, s_kill, s_kill + 2 * NS) for i in moving]
            rested = [r for r in rests if r is not None]   # (an opponent may push a stopped robot on)
            blind_cmds = sum(1 for i in range(5) for t, s, *_ in list(probe.cmds[i]) if s > t_last)
            base = probe.replaced(t_kill - a.down, t_kill, range(5))
            lag = probe.lag_ms(t_kill - a.down, t_kill)

            t_restart = time.monotonic()
            s_restart = probe.sim_ns_at(t_restart)
            log = launch.run / f"vision_tracker.restart{k + 1}.log"
            restarted = restart(procs, launch, "vision_tracker", log, sched)
            progress(f"trial {k + 1}: restarted vision_tracker (pid {restarted.pid})")
            wait_for(lambda: any(t > t_restart for t, _ in probe.frames[-3:]), 30.0, 0.01)
            t_frame = next((t for t, _ in list(probe.frames) if t > t_restart), None)
            if t_frame is None:
                stuck(restarted, log, f"trial {k + 1}")

            def resumed():
                return next(((t, p) for t, p in probe.full(after_ns=s_restart)
                             if sum(probe.own(p, i) and speed(p.commands[i]) > MOVING for i in range(5)) >= 2), None)
            wait_for(lambda: resumed() is not None, 30.0, 0.05)
            back = resumed()
            time.sleep(a.down)
            after = probe.replaced(back[0], time.monotonic(), range(5)) if back else (0, 0)

            lat = (stop[1].stamp_ns - t_last) / NS if stop else None
            ok = bool(stop is not None and lat <= VISION_TIMEOUT and stays and back)
            ok_all &= ok
            rows.append([k + 1, len(moving), ms(lat), ms(stop[0] - t_kill if stop else None),
                         f"{len(rested)} of {len(moving)}, last {ms((max(rested) - s_kill) / NS) if rested else '-'}",
                         "yes" if stays else "NO", blind_cmds, ms(t_frame - t_restart if t_frame else None),
                         ms(back[0] - t_restart if back else None), pct(*after), pct(*base),
                         f"{lag[0]:.0f} / {lag[1]:.0f}", check(ok)])
            trials.append(dict(s_kill=s_kill, s_stop=probe.sim_ns_at(stop[0]) if stop else None,
                               s_restart=s_restart, s_back=probe.sim_ns_at(back[0]) if back else None,
                               robots=moving))
            progress(f"trial {k + 1}: stop {ms(lat)} ms sim after the last frame, "
                     f"{ms(stop[0] - t_kill if stop else None)} ms wall after the kill: {check(ok)}")
        overruns = probe.game.get("realtime_overruns", "?")
    finally:
        procs.stop(launch.p)
        if restarted:
            procs.stop(restarted)
        sp.close()
    print(f"\nThe vision tracker SIGKILLed in a real-time match, then restarted; {a.down:g} s down; "
          f"{load0} at the start, {load()} at the end; sim realtime overruns {overruns}\n")
    print(table(["trial", "robots driving", "stop stamp - last frame stamp, sim ms", "kill -> stop packet, wall ms",
                 "at rest (truth) within 2 s, last after the kill, sim ms", "stays stopped", "cmd_vel while blind",
                 "restart -> first frame at the probe, wall ms", "restart -> driving again, wall ms",
                 "commands replaced after restart", "same, healthy baseline", "packet lag p50 / p95, ms",
                 "result"], rows))
    if trials:
        plot_trial(probe, trials[0], IMG / "bench_faults_vision.png",
                   "vision_tracker SIGKILLed in a real-time match, then restarted")
    return ok_all


# --- scenario 3: SIGINT to launch.sh ---------------------------------------------------------------
def bag_whole(path: Path) -> tuple[bool, str, int]:
    """(whole, why not, messages): summary with statistics, indexed read and CRC-checked linear read agree."""
    from mcap.reader import make_reader
    from mcap.records import Message
    from mcap.stream_reader import StreamReader
    try:
        with open(path, "rb") as f:
            summary = make_reader(f, validate_crcs=True).get_summary()
            if summary is None or summary.statistics is None:
                return False, "no summary", 0
            want = summary.statistics.message_count
            f.seek(0)
            indexed = sum(1 for _ in make_reader(f, validate_crcs=True).iter_messages())
        with open(path, "rb") as f:
            linear = sum(isinstance(r, Message) for r in StreamReader(f, validate_crcs=True).records)
    except Exception as e:  # noqa: BLE001 - any reader error means the file is not whole
        return False, f"{type(e).__name__}: {e}", 0
    if not indexed == linear == want:
        return False, f"statistics {want}, indexed {indexed}, linear {linear}", want
    return True, "", want


def sigint_trials(procs, tmp, a):
    rng = random.Random(a.seed)
    # ./launch.sh to the sim's first frame: bootstrap, the nodes' imports, 2 s discovery, the sim's start-up
    # and start_delay: 5 to 7 s here (2 cores, shared).
    startup = 6.0
    moments = [rng.uniform(0.0, startup) if k % 2 == 0 else rng.uniform(startup, startup + 8.0) for k in range(a.n)]
    rows, ok_all = [], True
    for k, when in enumerate(moments):
        bags = tmp / f"sigint_{k + 1}" / "bags"
        launch = Launch(procs, ["--clock", "realtime", "--duration", "60", "--bags", str(bags),
                                "--logs", str(tmp / f"sigint_{k + 1}" / "runs"), "--seed", str(k + 1)])
        time.sleep(max(0.0, when - (time.monotonic() - launch.t0)))
        t_int = time.monotonic()
        os.killpg(launch.p.pid, signal.SIGINT)
        try:
            rc = launch.p.wait(timeout=15.0)
        except subprocess.TimeoutExpired:
            rc = None
        stop_s = time.monotonic() - t_int
        left = procs.leftovers(launch.p)
        procs.kill_session(launch.p)
        time.sleep(0.1)   # the reader thread takes the last lines
        (tmp / f"sigint_{k + 1}" / "launch.out").write_text(launch.output())
        killed = re.findall(r"launch.sh: (\S+) did not stop within 5 s: killed", launch.output())
        files = sorted(bags.glob("*.mcap")) if bags.exists() else []
        verdicts = [bag_whole(f) for f in files]
        started = len(launch.pids)
        played = any("started sim" in line for line in launch.lines)
        ok = rc == 0 and not left and not killed and all(v[0] for v in verdicts)
        ok_all &= ok
        why = "; ".join(v[1] for v in verdicts if not v[0])
        if not files:
            phase = "start-up: no bag file yet"
        elif all(v[2] == 0 for v in verdicts):
            phase = "start-up: bag open, no frame yet"
        else:
            phase = "playing"
        rows.append([k + 1, f"{when:.2f}", phase, f"{started} of 11" if not played else "all 11", rc,
                     f"{stop_s:.2f}", ", ".join(killed) or "-", len(left), len(files), ", ".join(str(v[2]) for v in verdicts) or "-",
                     "yes" if all(v[0] for v in verdicts) else f"NO ({why})", check(ok)])
        progress(f"SIGINT {k + 1}/{a.n} at {when:.2f} s: exit {rc} in {stop_s:.2f} s, {len(files)} bag(s) "
                 f"{'whole' if all(v[0] for v in verdicts) else 'BROKEN: ' + why}, {len(left)} left: {check(ok)}")
    print(f"\nSIGINT to ./launch.sh's process group at {a.n} seeded random moments (seed {a.seed}), recording\n")
    print(table(["run", "SIGINT at, s", "phase (seen afterwards)", "nodes started", "exit", "stopped in, s",
                 "SIGKILLed after 5 s", "processes left", "bags", "messages", "bags whole", "result"], rows))
    n_ok = sum(r[-1] == "PASS" for r in rows)
    phases = {ph: sum(r[2] == ph for r in rows) for ph in dict.fromkeys(r[2] for r in rows)}
    print(f"\n{n_ok} of {a.n} runs passed; bags written {sum(r[8] for r in rows)}, all whole: "
          f"{all(r[10] == 'yes' for r in rows)}; phases: " + ", ".join(f"{k} {v}" for k, v in phases.items()))
    return ok_all


# --- scenario 4: soak --------------------------------------------------------------------------------
def rss_mb(pid: int) -> float | None:
    try:
        with open(f"/proc/{pid}/status") as f:
            m = re.search(r"VmRSS:\s+(\d+)", f.read())
        return int(m.group(1)) / 1024 if m else None
    except OSError:
        return None


def soak(procs, tmp, a):
    seconds = a.minutes * 60.0
    args = ["--clock", "lockstep", "--duration", f"{seconds:g}", "--logs", str(tmp / "runs"),
            "--bags", str(tmp / "bags"), "--seed", str(a.seed)]
    if a.no_record:
        args.append("--no-record")
    launch = Launch(procs, args)
    sp = Spinner(truth=False, radio_tx=False)
    probe = sp.probe
    samples = []           # (wall s, sim s, {node: rss MB})
    dead: dict[str, float] = {}
    t_print = 0.0
    try:
        wait_for(lambda: "sim" in launch.pids, 30.0)
        while launch.p.poll() is None:
            now = time.monotonic() - launch.t0
            rss = {n: rss_mb(pid) for n, pid in dict(launch.pids).items()}
            sim_t = probe.sim_time()
            if sim_t < seconds - 1.0:    # near the end the nodes are being stopped on purpose
                for n, v in rss.items():
                    if v is None and n not in dead:
                        dead[n] = sim_t
                        progress(f"{n} DIED at sim {sim_t:.1f} s")
            samples.append((now, sim_t, {n: v for n, v in rss.items() if v is not None}))
            if now - t_print >= 30.0:
                t_print = now
                total = sum(v for v in rss.values() if v)
                progress(f"soak: sim {sim_t:.0f} / {seconds:.0f} s after {now:.0f} s wall; RSS total {total:.0f} MB; "
                         f"lockstep timeouts {probe.game.get('lockstep_timeouts', '?')}")
            time.sleep(a.sample)
        rc = launch.p.wait()
    finally:
        procs.stop(launch.p)
        sp.close()
    out = launch.output()
    finished = "final score" in out
    during = [s for s in samples if 0 <= s[1] < seconds - 1.0]
    warm = [s for s in during if a.warmup <= s[1] < a.warmup + 10.0] or during[:3]
    end = during[-3:]
    rows, ok_all = [], rc == 0 and finished and not dead
    for n in launch.pids:
        w = [s[2][n] for s in warm if n in s[2]]
        e = [s[2][n] for s in end if n in s[2]]
        peak = max((s[2][n] for s in during if n in s[2]), default=None)
        if not w or not e:
            rows.append([n, "-", "-", "-", "-", "died" if n in dead else "no samples", "FAIL"])
            ok_all = False
            continue
        w0, e0 = statistics.median(w), statistics.median(e)
        growth = (e0 - w0) / w0
        ok = growth < 0.10 and n not in dead
        ok_all &= ok
        rows.append([n, f"{w0:.1f}", f"{e0:.1f}", f"{peak:.1f}", f"{100 * growth:+.1f}",
                     f"died at {dead[n]:.0f} s" if n in dead else "alive", check(ok)])
    wall = samples[-1][0] if samples else 0.0
    print(f"\nSoak: {a.minutes:g} sim minutes, lockstep, {'no bag' if a.no_record else 'recording'}, "
          f"{wall:.0f} s wall; launch.sh exit {rc}; lockstep timeouts {probe.game.get('lockstep_timeouts', '?')}; "
          f"{out.strip().splitlines()[-1] if out.strip() else ''}\n")
    print(f"RSS (MB) at the end of the warm-up (median over sim {a.warmup:g}..{a.warmup + 10:g} s) and at the end "
          f"(median of the last 3 samples, every {a.sample:g} s wall)\n")
    print(table(["node", "after warm-up", "end", "peak", "growth %", "process", "result (< 10 %)"], rows))
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.set_prop_cycle(color=plt.cm.tab20.colors)
    for n in launch.pids:
        pts = [(s[1], s[2][n]) for s in during if n in s[2]]
        if pts:
            ax.plot(*zip(*pts), label=n, lw=1)
    ax.axvline(a.warmup, color="grey", ls=":", lw=1)
    ax.set_xlabel("sim time, s")
    ax.set_ylabel("VmRSS, MB")
    ax.set_title(f"RSS per node over a {a.minutes:g}-minute lockstep soak")
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(IMG / "bench_faults_soak.png", dpi=110)
    progress(f"wrote {IMG / 'bench_faults_soak.png'}")
    return ok_all


# --- main ----------------------------------------------------------------------------------------
def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", choices=("controller", "vision", "sigint", "soak", "all"))
    ap.add_argument("--trials", type=int, default=None, help="controller: 4, vision: 2 kill/restart cycles")
    ap.add_argument("--down", type=float, default=2.0, help="wall s a killed node stays dead")
    ap.add_argument("--n", type=int, default=20, help="sigint: runs")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--minutes", type=float, default=30.0, help="soak: sim minutes")
    ap.add_argument("--warmup", type=float, default=30.0, help="soak: sim s before the first RSS reference")
    ap.add_argument("--sample", type=float, default=5.0, help="soak: wall s between RSS samples")
    ap.add_argument("--no-record", action="store_true", help="soak: without the bag recorder")
    ap.add_argument("--keep", action="store_true", help="keep the temporary run folders and bags")
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="cmsoccer_faults_"))
    progress(f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}, run folders and bags in {tmp}")
    procs = Procs()
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    results = {}
    try:
        todo = ["controller", "vision", "sigint"] if a.scenario == "all" else [a.scenario]
        for sc in todo:
            b = argparse.Namespace(**vars(a))
            if b.trials is None:
                b.trials = 2 if sc == "vision" else 4
            progress(f"scenario {sc}")
            results[sc] = {"controller": controller_trials, "vision": vision_trials, "sigint": sigint_trials,
                           "soak": soak}[sc](procs, tmp, b)
    finally:
        procs.stop_all()
    print("\n" + "; ".join(f"{k}: {check(v)}" for k, v in results.items()))
    ok = all(results.values()) and len(results) > 0
    if ok and not a.keep:
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        progress(f"run folders and bags kept in {tmp}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
