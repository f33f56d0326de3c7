"""radio_bridge node in an in-process executor: rate limit, watchdog, bad commands."""
from __future__ import annotations

from geometry_msgs.msg import PoseArray, TwistStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import UInt8MultiArray

from cmsoccer_control.radio_bridge_node import RadioBridgeNode
from cmsoccer_msgs_py import convert, radio, topics

NS = convert.NS


class Team(Node):
    """Publishes the clock, the frame tick and the five controllers' cmd_vel; decodes /radio/tx."""

    def __init__(self, ctx):
        super().__init__("fake_team", context=ctx)
        self.clock = self.create_publisher(Clock, "/clock", topics.CLOCK_QOS)
        self.tick = self.create_publisher(PoseArray, "/vision/yellow", topics.STATE_QOS)
        self.cmd = [self.create_publisher(TwistStamped, topics.robot_cmd_vel("yellow", i).name, topics.STATE_QOS)
                    for i in range(5)]
        self.packets = []
        self.create_subscription(UInt8MultiArray, "/radio/tx", self.on_radio, topics.RADIO_QOS)

    def on_radio(self, msg):
        pkt, why = radio.decode(bytes(msg.data))
        assert why is None
        self.packets.append(pkt)

    def frame(self, k, robots=range(5), v=0.3, w=0.0):
        ns = k * NS // 30
        self.clock.publish(Clock(clock=convert.stamp_from_ns(ns)))
        self.tick.publish(PoseArray(header=convert.header(ns)))
        for i in robots:
            m = TwistStamped(header=convert.header(ns, "base_link"))
            m.twist.linear.x, m.twist.angular.z = v, w
            self.cmd[i].publish(m)
        return ns


def start(executor, spin, ctx):
    bridge = RadioBridgeNode(context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True)])
    team = Team(ctx)
    executor.add_node(bridge)
    executor.add_node(team)
    assert spin(lambda: team.count_subscribers("/radio/tx") >= 0 and
                all(p.get_subscription_count() >= 1 for p in team.cmd) and
                team.tick.get_subscription_count() >= 1 and bridge.pub.get_subscription_count() >= 1)
    return bridge, team


def answered(team, ns):
    return any(p.stamp_ns == ns for p in team.packets)


def test_every_frame_answered_twenty_commands_per_second(executor, spin, ros_context):
    bridge, team = start(executor, spin, ros_context)
    for k in range(1, 61):
        ns = team.frame(k)
        assert spin(lambda: answered(team, ns), timeout=10), k
    frames = [p for p in team.packets if p.stamp_ns >= NS // 30]
    full = [p for p in frames if not p.ack_only]
    assert len(frames) == 60 and len(full) == 40          # 2 s: 40 commands per robot, 20 skipped frames
    assert all(len(p.commands) == 5 for p in full)
    c = full[-1].commands[2]
    assert abs(c.v_left - 0.3) < 1e-3 and abs(c.v_right - 0.3) < 1e-3
    assert bridge.stats["deadline_flushes"] == 0


def test_stale_cmd_vel_gets_a_stop_within_the_watchdog(executor, spin, ros_context):
    bridge, team = start(executor, spin, ros_context)
    for k in range(1, 11):
        ns = team.frame(k)
        assert spin(lambda: answered(team, ns))
    t_dead = ns
    for k in range(11, 21):                       # robot 3's controller is dead from frame 11
        ns = team.frame(k, robots=[0, 1, 2, 4])
        assert spin(lambda: answered(team, ns))
    stops = [p for p in team.packets if not p.ack_only and p.stamp_ns > t_dead
             and p.commands[3].v_left == 0.0 and p.commands[3].v_right == 0.0]
    assert stops and stops[0].stamp_ns - t_dead <= 0.1 * NS
    assert all(p.commands[0].v_left != 0.0 for p in stops)   # the others keep playing


def test_bad_commands_are_clamped_or_stopped(executor, spin, ros_context):
    bridge, team = start(executor, spin, ros_context)
    ns = team.frame(1, v=float("nan"))
    assert spin(lambda: answered(team, ns))
    ns = team.frame(2, v=3.0, w=10.0)
    assert spin(lambda: answered(team, ns))
    p1, p2 = [p for p in team.packets if not p.ack_only][:2]
    assert all((c.v_left, c.v_right) == (0.0, 0.0) for c in p1.commands)
    assert all(max(abs(c.v_left), abs(c.v_right)) <= 1.0 + 1e-9 for c in p2.commands)
    assert p2.commands[0].v_right > p2.commands[0].v_left      # still turning left
    assert bridge.stats["sanitized"] == 10


def test_watchdog_stops_robots_when_frames_stop(executor, spin, ros_context):
    bridge, team = start(executor, spin, ros_context)
    for k in range(1, 4):
        ns = team.frame(k)
        assert spin(lambda: answered(team, ns))
    n = len(team.packets)
    for k in range(4, 14):                         # vision died: only the clock goes on
        team.clock.publish(Clock(clock=convert.stamp_from_ns(k * NS // 30)))
        spin(lambda: False, timeout=0.02)
    late = team.packets[n:]
    assert any(not p.ack_only and all(c.v_left == 0.0 and c.v_right == 0.0 for c in p.commands) for p in late)
    assert bridge.stats["watchdog_stops"] >= 1


def test_frames_behind_the_clock_get_no_watchdog_stop(executor, spin, ros_context):
    """Real time: /clock comes straight from the sim, the frame tick and the commands ~100 ms later
    (vision and controller latency). Healthy controllers answering every frame must never be stopped."""
    bridge, team = start(executor, spin, ros_context)
    lag = 3                                          # frames: 100 ms between exposure and the answers
    for k in range(1, 31):
        team.clock.publish(Clock(clock=convert.stamp_from_ns((k + lag) * NS // 30)))
        spin(lambda: False, timeout=0.01)            # the clock arrives first, the timer may run
        ns = k * NS // 30
        team.tick.publish(PoseArray(header=convert.header(ns)))
        for i in range(5):
            m = TwistStamped(header=convert.header(ns, "base_link"))
            m.twist.linear.x = 0.3
            team.cmd[i].publish(m)
        assert spin(lambda: answered(team, ns))
    # (frame 1's tick came before any command: nobody was live yet, so it carries stops)
    full = [p for p in team.packets if not p.ack_only and p.stamp_ns >= 2 * NS // 30]
    assert len(full) == 19                           # 29 frames, two of three sent, no packet spent on stops
    assert all(c.v_left > 0.29 for p in full for c in p.commands)
    assert bridge.stats["watchdog_stops"] == 0
