"""team node in an in-process executor: n^2 candidates, targets for every robot."""
from __future__ import annotations

import dataclasses

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from nav_msgs.msg import Odometry, Path
from rclpy.node import Node
from rclpy.parameter import Parameter

from cmsoccer_control.team_node import TeamNode
from cmsoccer_msgs_py import convert, topics
from cmsoccer_msgs_py.types import BallState, Pose2D

NS = convert.NS


class Field(Node):
    def __init__(self, ctx):
        super().__init__("fake_field", context=ctx)
        self.ours = self.create_publisher(PoseArray, "/vision/yellow", topics.STATE_QOS)
        self.theirs = self.create_publisher(PoseArray, "/vision/blue", topics.STATE_QOS)
        self.ball = self.create_publisher(Odometry, "/ball/state", topics.STATE_QOS)
        self.pred = self.create_publisher(Path, "/ball/prediction", topics.STATE_QOS)
        self.decisions, self.targets = [], {i: [] for i in range(5)}
        self.create_subscription(DiagnosticArray, "/team/decision", self.decisions.append, topics.STATE_QOS)
        for i in range(5):
            self.create_subscription(Path, f"/yellow/robot_{i}/target", self.targets[i].append, topics.STATE_QOS)

    def frame(self, k, ball=True, opponents=True):
        ns = k * NS // 30
        if ball:
            self.ball.publish(convert.odometry_from_ball(ns, BallState(0.3, 0.1, 0.2, 0.0)))
        if opponents:
            self.opponents(ns)
        self.ours.publish(convert.pose_array(ns, [Pose2D(-1.2, 0.0, 0.0), Pose2D(-0.4, 0.3, 0.0),
                                                 Pose2D(-0.4, -0.3, 0.0), Pose2D(0.0, 0.5, 0.0),
                                                 Pose2D(0.1, -0.5, 0.0)]))
        return ns

    def opponents(self, ns):
        self.theirs.publish(convert.pose_array(ns, [Pose2D(1.2, 0.0, 0.0), Pose2D(0.8, 0.3, 0.0)]))

    def prediction(self, ns, n=10):
        """The ball filter's answer to frame ns: n future points of the ball rolling at 0.2 m/s (0: none)."""
        pts = [(0.3 + 0.2 * (j + 1) / 30, 0.1, 0.0) for j in range(n)]
        self.pred.publish(convert.path_from_poses(ns, pts, [ns + (j + 1) * NS // 30 for j in range(n)]))


def test_decision_lists_n_squared_candidates_and_every_robot_gets_a_target(executor, spin, ros_context):
    team = TeamNode(context=ros_context, parameter_overrides=[Parameter("use_sim_time", value=True)])
    field = Field(ros_context)
    executor.add_node(team)
    executor.add_node(field)
    assert spin(lambda: field.ours.get_subscription_count() >= 1 and field.ball.get_subscription_count() >= 1)
    for k in range(1, 6):
        ns = field.frame(k)
        assert spin(lambda: field.decisions and convert.ns_from_stamp(field.decisions[-1].header.stamp) == ns)
    arr = field.decisions[-1]
    cands = [s for s in arr.status if s.name.startswith("candidate")]
    assert len(cands) == 16                     # 4 attackers (robot 0 keeps goal): 4^2
    assert sum(s.message == "selected" for s in cands) == 1
    sel = convert.diagnostic_values([s for s in arr.status if s.name == "selection"][0])
    assert sel["candidates"] == "16"
    for kv in ("pr_shoot", "t_hat", "value"):
        assert all(kv in convert.diagnostic_values(s) for s in cands)
    assert spin(lambda: all(field.targets[i] for i in range(5)))
    active = int(sel["active"])
    f = field.targets[active][-1]
    assert len(f.poses) > 1                           # the active agent chases the ball as f(t)
    stamps = [convert.ns_from_stamp(q.header.stamp) for q in f.poses]
    assert stamps[0] == convert.ns_from_stamp(f.header.stamp) and stamps[-1] - stamps[0] == 60 * NS // 30
    assert len(f.poses) == 2                          # no /ball/prediction: the ball stays, f(t) is its two ends
    assert len(field.targets[0][-1].poses) == 1       # the goalie has a stationary target


def synced_team(executor, spin, ctx):
    """A team node with sync_wait far longer than any test (nothing is released by the wall clock)."""
    team = TeamNode(context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True),
                                                      Parameter("sync_wait", value=5.0)])
    field = Field(ctx)
    executor.add_node(team)
    executor.add_node(field)
    assert spin(lambda: field.ours.get_subscription_count() >= 1 and field.pred.get_subscription_count() >= 1)
    return team, field


def _held(team, ns) -> bool:
    return any(h[0] == ns for h in team.sync.gate.held)


def test_sync_wait_plans_a_frame_only_with_the_opponents_and_the_ball_filters_answer(executor, spin, ros_context):
    """Lockstep (sync_wait > 0): frame k is planned with the opponents' frame k and the ball filter's
    answer to it (an empty prediction: no estimate; a trajectory: with its /ball/state), whichever
    order they arrive in. sync_wait is far longer than the test: no release by the wall clock."""
    team, field = synced_team(executor, spin, ros_context)
    ns = field.frame(1, ball=False, opponents=False)
    assert spin(lambda: _held(team, ns))
    field.opponents(ns)
    assert spin(lambda: team.opponents_ns == ns)
    assert _held(team, ns) and not field.targets[1]               # no answer from the ball filter yet
    field.prediction(ns, n=0)                                      # no estimate: formation, no decision
    assert spin(lambda: field.targets[1] and convert.ns_from_stamp(field.targets[1][-1].header.stamp) == ns)
    assert not field.decisions
    ns = field.frame(2, ball=False)
    field.prediction(ns)                                           # a trajectory, its state not here yet
    assert spin(lambda: (ns, False) in team.answers and team.opponents_ns == ns and _held(team, ns))
    assert not field.decisions
    field.ball.publish(convert.odometry_from_ball(ns, BallState(0.3, 0.1, 0.2, 0.0)))
    assert spin(lambda: field.decisions and convert.ns_from_stamp(field.decisions[-1].header.stamp) == ns)
    mine = field.targets[int(convert.diagnostic_values(
        [s for s in field.decisions[-1].status if s.name == "selection"][0])["active"])]
    assert spin(lambda: convert.ns_from_stamp(mine[-1].header.stamp) == ns)
    xs = [q.pose.position.x for q in mine[-1].poses]
    assert abs(xs[-1] - (0.3 + 0.2 * 10 / 30)) < 1e-9             # f(t) ends where the predicted roll ends
    assert team.sync.gate.timeouts == 0


def test_sync_wait_plans_a_frame_that_waited_with_its_own_opponents(executor, spin, ros_context):
    """Frame 1 waits for the ball filter while frame 2's tick and opponents arrive: frame 1 is still
    planned first, with frame 1's opponents, not the newer ones (frame 3, with frame 1's opponents
    again and no wait, values every candidate the same)."""
    team, field = synced_team(executor, spin, ros_context)
    blockers = [Pose2D(1.35, 0.0, 0.0), Pose2D(1.0, 0.05, 0.0)]       # in front of the goal we attack
    ball = lambda ns: field.ball.publish(convert.odometry_from_ball(ns, BallState(0.3, 0.1, 0.2, 0.0)))
    ns1 = field.frame(1, ball=False)
    ns2 = field.frame(2, ball=False, opponents=False)
    field.theirs.publish(convert.pose_array(ns2, blockers))
    assert spin(lambda: _held(team, ns2) and team.opponents_ns == ns2)
    assert not field.decisions
    for ns in (ns1, ns2):
        ball(ns)
        field.prediction(ns)
    ns3 = field.frame(3, ball=False)
    ball(ns3)
    field.prediction(ns3)
    assert spin(lambda: len(field.decisions) == 3)
    pr = [[convert.diagnostic_values(s)["pr_shoot"] for s in d.status if s.name.startswith("candidate")]
          for d in field.decisions]
    assert [convert.ns_from_stamp(d.header.stamp) for d in field.decisions] == [ns1, ns2, ns3]
    assert pr[0] == pr[2] != pr[1]
    assert team.sync.gate.timeouts == 0


def test_node_defaults_are_the_pure_team_defaults():
    """bench/quick_match.py plays team_plan.TeamParams(); the graph must play the same team."""
    from cmsoccer_control import team_node, team_plan
    defaults = {p.name: p.default for p in team_node.PARAMS}
    tp = team_plan.TeamParams()
    for f in dataclasses.fields(tp):
        assert defaults[f.name] == getattr(tp, f.name), f.name


def test_every_team_parameter_reaches_the_pure_team_params(ros_context):
    """Each TeamParams field set by its node parameter (none left at its default) arrives in the
    TeamParams the node plays."""
    from cmsoccer_control import team_plan
    changed = dict(selector="always_shoot", goalie_id=1, pass_lead=0.07, horizon=1.5, pressers=2,
                   clear_radius=0.4, area_depth=0.2, area_half_width=0.4, goalie_predict=False,
                   shoot_at_meeting=True, shoot_sections=False, pressers_own_aim=False)
    fields = {f.name for f in dataclasses.fields(team_plan.TeamParams)}
    assert set(changed) == fields - {"team"}
    defaults = team_plan.TeamParams()
    assert all(v != getattr(defaults, k) for k, v in changed.items())
    team = TeamNode(context=ros_context, parameter_overrides=[
        Parameter("use_sim_time", value=True), *(Parameter(k, value=v) for k, v in changed.items())])
    try:
        assert team.team_params == team_plan.TeamParams(**changed)
    finally:
        team.destroy_node()


def test_a_misspelt_parameter_is_named_not_silently_ignored(ros_context, capfd):
    """rclpy keeps an override the node never declares and ignores it (`-p presers:=2`);
    the shared runner logs an error naming it (log_unknown_overrides) and the node runs on."""
    from cmsoccer_msgs_py.params import log_unknown_overrides
    team = TeamNode(context=ros_context, parameter_overrides=[
        Parameter("use_sim_time", value=True), Parameter("pressers", value=2), Parameter("presers", value=1)])
    try:
        assert team.get_parameter("pressers").value == 2        # the declared one took effect
        assert log_unknown_overrides(team) == ["presers"]
        assert "unknown parameter(s) presers" in capfd.readouterr().err
    finally:
        team.destroy_node()
