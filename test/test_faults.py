"""Faults on the whole graph in one in-process executor, lockstep, judged in sim time.

The real nodes (sim, vision_tracker, ball_filter, team, five
motion_controllers, radio_bridge) play the default match; a probe node decodes
/radio/tx and keeps every cmd_vel, /vision/yellow stamp and truth pose. A
node's death is its removal from the executor and destroy_node (its
subscriptions and publishers leave the graph at once; a killed process, which
DDS notices only later, is bench/faults.py's job). Every limit is in sim time
(packet stamps), never wall time.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from geometry_msgs.msg import PoseArray, TwistStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import UInt8MultiArray

from cmsoccer_control.ball_filter_node import BallFilterNode
from cmsoccer_control.motion import wheels_from_twist
from cmsoccer_control.motion_controller_node import MotionControllerNode
from cmsoccer_control.radio_bridge_node import RadioBridgeNode
from cmsoccer_control.team_node import TeamNode
from cmsoccer_control.vision_tracker_node import VisionTrackerNode
from cmsoccer_msgs_py import bag, convert, radio, topics
from cmsoccer_sim.match_stats import at_rest_from
from cmsoccer_sim.sim_node import SimNode

NS = convert.NS
ROOT = Path(__file__).resolve().parents[1]
ST = [Parameter("use_sim_time", value=True)]
WATCHDOG = 0.1        # radio_bridge's default `watchdog`, s
VISION_TIMEOUT = 0.2  # motion_controller's default `vision_timeout`, s
MOVING = 0.05         # a wheel command faster than this (m/s) counts as driving


class Probe(Node):
    def __init__(self, ctx):
        super().__init__("fault_probe", context=ctx)
        self.packets: list[radio.RadioPacket] = []
        self.cmds = {i: {} for i in range(5)}      # robot -> stamp -> (v_l, v_r) as the bridge computes them
        self.frames: list[int] = []                 # /vision/yellow stamps
        self.truth: list[tuple[int, np.ndarray]] = []
        self.create_subscription(UInt8MultiArray, topics.RADIO_TX.name, self.on_radio, topics.RADIO_TX.qos)
        for i in range(5):
            t = topics.robot_cmd_vel("yellow", i)
            self.create_subscription(TwistStamped, t.name, lambda m, i=i: self.on_cmd(i, m), t.qos)
        v = topics.vision_team("yellow")
        self.create_subscription(PoseArray, v.name, lambda m: self.frames.append(convert.ns_from_stamp(m.header.stamp)),
                                 v.qos)
        t = topics.truth_team("yellow")
        self.create_subscription(PoseArray, t.name, self.on_truth, t.qos)

    def on_radio(self, msg):
        pkt, why = radio.decode(bytes(msg.data))
        assert why is None, why
        self.packets.append(pkt)

    def on_cmd(self, i, msg):
        self.cmds[i][convert.ns_from_stamp(msg.header.stamp)] = wheels_from_twist(msg.twist.linear.x,
                                                                                 msg.twist.angular.z, 0.10)

    def on_truth(self, msg):
        poses = convert.poses_from_array(msg)
        self.truth.append((convert.ns_from_stamp(msg.header.stamp), np.array([(q.x, q.y, q.phi) for q in poses])))

    def full(self, after_ns=-1, before_ns=None):
        return [p for p in self.packets if not p.ack_only and p.stamp_ns > after_ns
                and (before_ns is None or p.stamp_ns < before_ns)]

    def at_rest_by(self, robot, t0_ns, t1_ns, window_ns=NS // 10, tol=0.002, tol_phi=0.02):
        """First truth stamp in [t0, t1] from which the robot is at rest (match_stats.at_rest_from)."""
        return at_rest_from(self.truth, robot, t0_ns, t1_ns, window_ns, tol, tol_phi)


def controller(ctx, i):
    return MotionControllerNode(context=ctx, namespace=f"/yellow/robot_{i}",
                                parameter_overrides=ST + [Parameter("robot_id", value=i)])


def start_graph(executor, spin, ctx, lockstep_timeout=0.5, opponent="mix"):
    sim = SimNode(context=ctx, parameter_overrides=[Parameter("clock", value="lockstep"), Parameter("seed", value=1),
                                                    Parameter("start_delay", value=0.05),
                                                    Parameter("opponent", value=opponent),
                                                    Parameter("lockstep_timeout", value=lockstep_timeout)])
    g = {"sim": sim, "vision": VisionTrackerNode(context=ctx, parameter_overrides=ST),
         "ball_filter": BallFilterNode(context=ctx, parameter_overrides=ST),
         "team": TeamNode(context=ctx, parameter_overrides=ST),
         "bridge": RadioBridgeNode(context=ctx, parameter_overrides=ST), "probe": Probe(ctx)}
    g.update({f"mc{i}": controller(ctx, i) for i in range(5)})
    for node in g.values():
        executor.add_node(node)
    return g


def run_until(spin, g, t):
    """Spin until sim time t, and until the probe has the truth of that frame."""
    probe, ns = g["probe"], round(t * NS)
    assert spin(lambda: g["sim"].sim_ns >= ns and probe.truth and probe.truth[-1][0] >= ns, timeout=120.0), \
        f"sim stuck at {g['sim'].sim_ns / NS} s"


def kill(executor, g, name):
    node = g.pop(name)
    executor.remove_node(node)
    node.destroy_node()


def stop_of(packets, robots):
    """The first packet in which every one of `robots` is commanded (0, 0)."""
    return next((p for p in packets if all((p.commands[i].v_left, p.commands[i].v_right) == (0.0, 0.0)
                                           for i in robots)), None)


def own_command(probe, pkt, i):
    """True if robot i's command in pkt is one its controller sent for a frame at most the bridge's
    staleness limit (watchdog - 1/rate) older than the packet: a live command, no watchdog stop."""
    c = pkt.commands[i]
    return any(pkt.stamp_ns - round((WATCHDOG - 0.05) * NS) <= s <= pkt.stamp_ns
               and abs(c.v_left - v[0]) < 2e-3 and abs(c.v_right - v[1]) < 2e-3 for s, v in probe.cmds[i].items())


def test_killed_controller_is_stopped_by_the_watchdog_and_resumes_when_restarted(executor, spin, ros_context):
    g = start_graph(executor, spin, ros_context)
    probe, bridge = g["probe"], g["bridge"]
    run_until(spin, g, 1.5)
    last = probe.full()[-1]
    speeds = {c.robot_id: max(abs(c.v_left), abs(c.v_right)) for c in last.commands if c.robot_id != 0}
    victim = max(speeds, key=speeds.get)
    assert speeds[victim] > MOVING, f"no field player drives at 1.5 s: {speeds}"
    others = [i for i in range(5) if i != victim]

    kill(executor, g, f"mc{victim}")
    t_kill = g["sim"].sim_ns
    wheels = record_wheel_speeds(g["sim"], victim)
    run_until(spin, g, t_kill / NS + 1.0)
    t_last = bridge.latest[victim].stamp_ns      # the last command the bridge got from it (some were in flight)
    assert t_last <= t_kill
    down = probe.full(after_ns=t_last)
    stop = stop_of(down, [victim])
    assert stop is not None, "the dead controller's robot was never stopped"
    assert stop.stamp_ns - t_last <= WATCHDOG * NS, (stop.stamp_ns - t_last) / NS
    assert all(stop_of([p], [victim]) for p in down if p.stamp_ns >= stop.stamp_ns)   # and stays stopped
    # The others kept playing: each packet carries their own answer to that frame, and they drive.
    assert all(own_command(probe, p, i) for p in down for i in others)
    assert any(max(abs(p.commands[i].v_left), abs(p.commands[i].v_right)) > MOVING for p in down for i in others)
    # Its wheels come to rest (a stop from 1 m/s takes 0.33 s at the wheels' 3 m/s^2) and stay so. The
    # wheels, not the body: a team-mate pressing the same ball may push the stopped robot (with the
    # pressers' own aims on, one did, at 0.5 m/s, 0.12 m from it, in this very scene).
    rest = [w for s, w in wheels if s >= stop.stamp_ns + NS // 2]
    assert rest and all(max(abs(w[0]), abs(w[1])) < 0.01 for w in rest), rest[0]

    g[f"mc{victim}"] = restarted = controller(ros_context, victim)
    executor.add_node(restarted)
    t_restart = g["sim"].sim_ns
    run_until(spin, g, t_restart / NS + 1.5)
    back = [p for p in probe.full(after_ns=t_restart) if own_command(probe, p, victim)]
    assert back, "the restarted controller's commands never reached the radio"
    assert any(max(abs(p.commands[victim].v_left), abs(p.commands[victim].v_right)) > MOVING for p in back)
    assert all(own_command(probe, p, i) for p in probe.full(after_ns=back[0].stamp_ns) for i in range(5))


def record_wheel_speeds(sim, robot):
    """[(sim ns, (v_left, v_right))] of our robot's actual wheel speeds (the motor model's, not the
    command) after every physics step from now on; each stamp is its step's start (sim_ns moves on
    after world.step returns), 1/240 s early, which the checks' half second does not notice."""
    taken, step, r = [], sim.world.step, sim.world.robots[("yellow", robot)]

    def spy():
        step()
        taken.append((sim.sim_ns, tuple(r.wheels.tolist())))
    sim.world.step = spy
    return taken


def set_lockstep_timeout(sim, seconds):
    """Change the sim's lockstep wait mid-run, as `ros2 param set /sim lockstep_timeout` would."""
    assert sim.set_parameters([Parameter("lockstep_timeout", value=seconds)])[0].successful


def record_wheels(sim):
    """[(sim ns, team, robot, v_left, v_right)] of every wheel command the sim's world takes from now on."""
    taken, set_wheels = [], sim.world.set_wheels

    def spy(team, i, v_left, v_right):
        taken.append((sim.sim_ns, team, i, v_left, v_right))
        set_wheels(team, i, v_left, v_right)
    sim.world.set_wheels = spy
    return taken


def test_killed_vision_stops_every_robot_within_the_vision_timeout_and_play_resumes(executor, spin, ros_context):
    # Opponents stand still: a scripted chaser driving into a stopped robot pushes it at ~0.035 m/s, which the
    # at-rest check (0.02 m/s) cannot tell from driving (it failed 3 runs in 5 so, depending on the match).
    # Play up to the kill waits up to the default 0.5 s for each answer. With a 0.05 s wait from the start,
    # 43 and 44 of the 45 frames timed out in two runs (this one-thread executor answers in about that), so
    # the match at the kill, and the robots' speeds, differed run to run (CI once found robot 3 still moving
    # 0.5 s after the stop); with 0.5 s, none did and the robots' commands at the kill were the same.
    g = start_graph(executor, spin, ros_context, opponent="static")
    probe, sim = g["probe"], g["sim"]
    run_until(spin, g, 1.5)
    moving = [c.robot_id for c in probe.full()[-1].commands if max(abs(c.v_left), abs(c.v_right)) > MOVING]
    assert len(moving) >= 2, moving

    kill(executor, g, "vision")
    # With nothing answering the frames while vision is down, lockstep advances on its timeout: keep it short.
    set_lockstep_timeout(sim, 0.05)
    wheels = record_wheels(sim)
    t_kill = sim.sim_ns
    run_until(spin, g, t_kill / NS + 1.0)
    t_last = max(probe.frames)                   # the last frame vision published (some were in flight)
    assert t_last <= t_kill                      # none while it is dead
    down = [p for p in probe.packets if p.stamp_ns > t_last and not p.ack_only]
    stop = stop_of(down, range(5))
    assert stop is not None, "no packet stopped the robots after vision died"
    assert stop.stamp_ns - t_last <= VISION_TIMEOUT * NS, (stop.stamp_ns - t_last) / NS
    assert all(stop_of([p], range(5)) for p in down if p.stamp_ns >= stop.stamp_ns)
    # Each robot comes to rest within 0.5 s of the stop reaching its wheels. That moment is in sim time,
    # but how many frames after the packet's stamp it comes is not: while the sim advances on its wall-time
    # timeout, a slow executor lets it run frames ahead before the packet arrives.
    for i in moving:
        took = next((t for t, team, j, vl, vr in wheels if (team, j) == ("yellow", i) and t >= stop.stamp_ns
                     and (vl, vr) == (0.0, 0.0)), None)
        assert took is not None, f"robot {i}'s wheels never took the stop"
        assert probe.at_rest_by(i, took, took + NS // 2) is not None, (i, took / NS)

    # Play again: back to the default lockstep timeout, so that a wall-time stall of this one-thread executor
    # (a loaded machine) cannot advance the sim past unanswered frames and let the watchdog stop robots.
    set_lockstep_timeout(sim, 0.5)
    g["vision"] = VisionTrackerNode(context=ros_context, parameter_overrides=ST)
    executor.add_node(g["vision"])
    t_restart = g["sim"].sim_ns
    assert spin(lambda: probe.frames[-1] > t_restart, timeout=60.0), "no frames from the restarted tracker"
    first = probe.frames[-1]
    # Each controller's subscription discovers the new tracker on its own (DDS), the probe's may be first:
    # play has resumed once every controller has answered a frame of the new tracker.
    assert spin(lambda: all(any(s > t_restart for s in probe.cmds[i]) for i in range(5)), timeout=60.0), \
        "a controller never answered the restarted tracker"
    answered = max(min(s for s in probe.cmds[i] if s > t_restart) for i in range(5))
    assert answered - first <= NS // 2, (answered - first) / NS
    run_until(spin, g, answered / NS + 1.5)
    resumed = probe.full(after_ns=answered)
    assert resumed and all(own_command(probe, p, i) for p in resumed for i in range(5))
    assert sum(max(abs(c.v_left), abs(c.v_right)) > MOVING for c in resumed[-1].commands) >= 2


class Camera(Node):
    """Streams /clock and incompressible 200 KB frames: the recorder's chunks fill and flush all the time."""

    def __init__(self, ctx):
        super().__init__("fault_camera", context=ctx)
        self.clock = self.create_publisher(topics.CLOCK.type, topics.CLOCK.name, topics.CLOCK.qos)
        self.image = self.create_publisher(topics.CAMERA_IMAGE.type, topics.CAMERA_IMAGE.name, topics.IMAGE_QOS)
        self.k = 0

    def frame(self):
        ns = self.k * NS // 30
        self.k += 1
        self.clock.publish(topics.CLOCK.type(clock=convert.stamp_from_ns(ns)))
        img = topics.CAMERA_IMAGE.type(header=convert.header(ns), height=1, width=200_000, encoding="mono8",
                                       step=200_000)
        img.data = os.urandom(200_000)
        self.image.publish(img)


def mcap_counts(path):
    """(statistics.message_count or None, messages an indexed read finds, messages a linear CRC-checked read finds)."""
    from mcap.reader import make_reader
    from mcap.records import Message
    from mcap.stream_reader import StreamReader
    with open(path, "rb") as f:
        summary = make_reader(f, validate_crcs=True).get_summary()
        f.seek(0)
        indexed = sum(1 for _ in make_reader(f, validate_crcs=True).iter_messages()) if summary else 0
    with open(path, "rb") as f:
        linear = sum(isinstance(r, Message) for r in StreamReader(f, validate_crcs=True).records)
    return (summary.statistics.message_count if summary and summary.statistics else None), indexed, linear


def test_recorder_bag_is_whole_after_ctrl_c_while_writing_and_more_signals(executor, spin, ros_context, tmp_path):
    """Ctrl-C lands while the recorder is busy writing (a KeyboardInterrupt raised inside the bag
    writer once left a summary counting messages no chunk held), and keeps coming while it closes."""
    cmd = [sys.executable, "-m", "cmsoccer_control.bag_recorder_node", "--ros-args", "-p", f"folder:={tmp_path}",
           "-p", "image_every:=1"]
    p = subprocess.Popen(cmd, cwd=ROOT, env=dict(os.environ, PYTHONUNBUFFERED="1"), stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    try:
        cam = Camera(ros_context)
        executor.add_node(cam)
        assert spin(lambda: cam.image.get_subscription_count() >= 1 and cam.clock.get_subscription_count() >= 1,
                    timeout=30.0), "the recorder never subscribed"
        # It records: frames until its first chunk is on disk (a 4 MiB chunk holds ~20 of these frames;
        # frames sent before its reader has matched our writer are lost, so a fixed count is not enough).
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and not any(f.stat().st_size > 1_000_000 for f in tmp_path.glob("*.mcap")):
            cam.frame()
            executor.spin_once(timeout_sec=0.005)
        assert any(f.stat().st_size > 1_000_000 for f in tmp_path.glob("*.mcap")), "the recorder wrote no chunk"
        sent = 0
        while p.poll() is None and sent < 3000:  # Ctrl-C while frames keep coming, and again and again
            p.send_signal(signal.SIGINT)
            sent += 1
            cam.frame()
            executor.spin_once(timeout_sec=0.002)
        out = p.communicate(timeout=20)[0]
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert sent > 1
    assert p.returncode == 0, out
    (path,) = tmp_path.glob("*.mcap")
    stats, indexed, linear = mcap_counts(path)
    assert stats is not None and stats > 0, out
    assert stats == indexed == linear, (stats, indexed, linear)
    assert "bag closed" in out


BUSY_NODE = """
import sys
from pathlib import Path
from rclpy.node import Node
from cmsoccer_msgs_py.runner import run

FLAG = Path(sys.argv[1])

class Busy(Node):
    def __init__(self):
        super().__init__("busy")
        self.timer = self.create_timer(0.01, self.work)

    def work(self):
        self.timer.cancel()
        print("callback started", flush=True)
        n = 0
        while not FLAG.exists():     # pure Python: a KeyboardInterrupt would land in here
            n += 1
        print("callback finished", flush=True)

    def destroy_node(self):
        print("destroyed", flush=True)
        return super().destroy_node()

raise SystemExit(run(Busy, "busy", "", [], sys.argv[:1]))
"""


def test_stop_signal_never_interrupts_a_running_callback(tmp_path):
    """The runner turns SIGINT / SIGTERM into a flag the spin loop checks: a callback (a bag writer
    halfway through a chunk) always finishes, then the node is destroyed and the process exits 0."""
    flag = tmp_path / "go"
    for sig in (signal.SIGINT, signal.SIGTERM):
        flag.unlink(missing_ok=True)
        p = subprocess.Popen([sys.executable, "-c", BUSY_NODE, str(flag)], cwd=ROOT, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
        try:
            first = p.stdout.readline()
            assert "callback started" in first, first + p.communicate(timeout=20)[0]
            p.send_signal(sig)
            time.sleep(0.2)   # (only so that the old behaviour, an exception in the loop, would show)
            flag.touch()
            out = first + p.communicate(timeout=20)[0]
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()
        assert p.returncode == 0, out
        assert "callback finished" in out and "destroyed" in out and "Traceback" not in out, out
