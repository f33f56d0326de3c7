"""team node: the paper's decision-theoretic action selection, every camera frame.

Inputs: /vision/<team> (the frame tick and our poses), /vision/<opponent>,
/ball/state and /ball/prediction. Each frame it builds the n^2 candidates
(each attacker shoots, or passes to another who then shoots) with T_hat from
the motion controller's own functions, selects (with hysteresis against
flapping), and publishes every robot's target and /team/decision.

With `sync_wait` > 0 (./launch.sh --clock lockstep) frame k is planned only
once the opponents' frame k and the ball filter's answer to it are here
(/ball/prediction stamped k, empty when the filter has no estimate, and then
/ball/state k), or after sync_wait of wall time, counted; frames are planned
in order, each with the inputs of its own stamp (the newest at or before
it). Planning on whatever had arrived made a seeded lockstep match differ
from run to run: without a ball in the image the filter answers on the same
tick as the team.
"""
from __future__ import annotations

import collections

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Path
from rclpy.node import Node

from cmsoccer_control import team_plan
from cmsoccer_control.team_play import HysteresisSelector, ProbabilityParams, action_values
from cmsoccer_control.weights import load_weights
from cmsoccer_msgs_py import convert, topics
from cmsoccer_msgs_py.field import ROBOTS_PER_TEAM, TEAMS, other_team
from cmsoccer_msgs_py.frame_sync import at_or_before
from cmsoccer_msgs_py.params import Param, dataclass_params, declare_all
from cmsoccer_msgs_py.paths import config_file
from cmsoccer_msgs_py.runner import run
from cmsoccer_msgs_py.synced import SyncedFrames

NS = convert.NS
DT = team_plan.DT

PROB_DOCS = {
    "shoot_max": ("Pr_shoot with a wide-open goal close by", 0.0, 1.0),
    "shoot_width_ref": ("open goal angle (rad) at which Pr_shoot reaches 63 % of shoot_max", 1e-3, 3.2),
    "shoot_dist_free": ("distance to goal (m) below which distance does not lower Pr_shoot", 0.0, 5.0),
    "shoot_dist_scale": ("decay length (m) of Pr_shoot with distance beyond shoot_dist_free", 1e-3, 50.0),
    "shoot_blocked": ("Pr_shoot's angle factor for a fully blocked goal (a pushed ball is deflected)", 0.0, 1.0),
    "pass_max": ("Pr_pass of a short, clear, quickly received pass", 0.0, 1.0),
    "pass_block": ("how much an opponent on the pass line lowers Pr_pass", 0.0, 1.0),
    "pass_lane_width": ("width scale (m) of an opponent's influence beside the pass line", 1e-3, 5.0),
    "pass_dist_free": ("pass length (m) below which length does not lower Pr_pass", 0.0, 5.0),
    "pass_dist_scale": ("decay length (m) of Pr_pass with pass length", 1e-3, 50.0),
    "pass_time_scale": ("decay time (s) of Pr_pass with the receiver's time to its spot", 1e-3, 60.0),
    "pass_back_scale": ("decay length (m) of Pr_pass with how much farther from their goal the receiver is "
                        "than the ball (0 = no penalty)", 0.0, 50.0),
    "opponent_radius": ("radius of an opponent when it blocks a shot or pass, m", 0.0, 0.5),
}
PARAMS = [
    Param("team", "yellow", "our team", choices=TEAMS),
    Param("selector", "paper", "action selection: the paper's Value = Pr / T_hat, or a baseline",
          choices=team_plan.SELECTORS),
    Param("goalie_id", 0, "our robot that keeps goal (not an attacker)", 0, 4),
    Param("hysteresis", 0.10, "switch the selected action only if another is this much better", 0.0, 10.0),
    Param("pass_lead", 0.05, "a pass aims this far in front of the receiver, m", 0.0, 1.0),
    Param("weights_file", "", "T_hat weights YAML ('' = share/cmsoccer/config/motion_weights.yaml)"),
    Param("ball_timeout", 0.5, "s without /ball/state before the team falls back to formation", 0.05, 60.0),
    Param("horizon", 2.0, "horizon of the intercept search over the ball's prediction, s", 0.1, 10.0),
    Param("pressers", 3, "robots besides the active one that also go for the ball (beyond the paper)", 0, 3),
    Param("clear_radius", 0.5, "within this distance of our goal centre the ball is pushed straight away from "
          "our goal, m (0 = off)", 0.0, 3.0),
    Param("area_depth", 0.25, "depth of our defense area, m: a ball in it is the goalie's, field players keep "
          "out (0 = off)", 0.0, 1.0),
    Param("area_half_width", 0.45, "half width of our defense area, m", 0.0, 0.76),
    Param("goalie_predict", True, "the goalie goes where the predicted ball path crosses its line"),
    Param("shoot_at_meeting", False, "aim and value each attacker's shot from where it meets the moving ball, "
          "not from the ball now (beyond the paper)"),
    Param("shoot_sections", True, "each attacker's shot takes the aim (any open goal section, or a post of a "
          "blocked goal) with the highest Pr_shoot / T_hat, not only the widest section's (beyond the paper)"),
    Param("pressers_own_aim", True, "each presser pushes along its own shot's theta* (with shoot_sections, the "
          "aim of highest Pr_shoot / T_hat for that robot), not the widest section's (beyond the paper)"),
    Param("target_tolerance", 0.001, "a trajectory target is sent as the fewest poses that linear interpolation "
          "reproduces within this, m and rad (0 = one pose per frame)", 0.0, 0.05),
    Param("sync_wait", 0.0, "wall s a camera frame waits for the opponents' frame and the ball filter's answer "
          "to it (0 = plan at once on what has arrived; ./launch.sh --clock lockstep: 0.75, so that a seeded "
          "match repeats)", 0.0, 5.0),
] + dataclass_params(ProbabilityParams(), PROB_DOCS)
DESCRIPTION = "decision-theoretic action selection (Value = Pr / T_hat) and role targets for five robots"


class TeamNode(Node):
    def __init__(self, **kwargs):
        super().__init__("team", **kwargs)
        p = self.p = declare_all(self, PARAMS)
        self.team, self.opp = p.team, other_team(p.team)
        self.prob = ProbabilityParams.from_dict({k: getattr(p, k) for k in PROB_DOCS})
        self.weights = load_weights(p.weights_file or config_file("motion_weights.yaml"))
        self.selector = HysteresisSelector(p.hysteresis)
        self.team_params = team_plan.TeamParams(
            team=p.team, selector=p.selector, goalie_id=p.goalie_id, pass_lead=p.pass_lead, horizon=p.horizon,
            pressers=p.pressers, clear_radius=p.clear_radius, area_depth=p.area_depth,
            area_half_width=p.area_half_width, goalie_predict=p.goalie_predict,
            shoot_at_meeting=p.shoot_at_meeting, shoot_sections=p.shoot_sections,
            pressers_own_aim=p.pressers_own_aim)
        self.answers = collections.deque(maxlen=8)  # (stamp, empty?) of the newest /ball/predictions
        # the newest few inputs by stamp, oldest first: (ns, (ns, x, y, vx, vy)), (ns, (ns, (N, 2) positions
        # at t = (k+1) DT)), (ns, (N, 2) opponents)
        self.balls, self.predictions, self.opponent_frames = (collections.deque(maxlen=8) for _ in range(3))
        self.rejected_balls = collections.deque(maxlen=8)  # stamps of /ball/state messages rejected
        self.first_ns = None
        self.decisions = 0
        self.pub_target = {i: self.create_publisher(Path, topics.robot_target(self.team, i).name, topics.STATE_QOS)
                           for i in range(ROBOTS_PER_TEAM)}
        self.pub_decision = self.create_publisher(DiagnosticArray, topics.TEAM_DECISION.name,
                                                  topics.TEAM_DECISION.qos)
        self.create_subscription(topics.BALL_STATE.type, topics.BALL_STATE.name, self.on_ball, topics.BALL_STATE.qos)
        self.create_subscription(topics.BALL_PREDICTION.type, topics.BALL_PREDICTION.name, self.on_prediction,
                                 topics.BALL_PREDICTION.qos)
        theirs, ours = topics.vision_team(self.opp), topics.vision_team(self.team)
        self.create_subscription(theirs.type, theirs.name, self.on_opponents, theirs.qos)
        self.create_subscription(ours.type, ours.name, self.on_frame, ours.qos)
        self.sync = SyncedFrames(self, p.sync_wait, self._inputs_here, self._plan,
                                 "the opponents' frame or the ball filter's answer")

    # --- inputs ---------------------------------------------------------------------------------
    def on_ball(self, msg) -> None:
        try:
            b = convert.ball_from_odometry(msg)
        except ValueError as e:
            self.get_logger().error(f"/ball/state rejected: {e}", throttle_duration_sec=2.0)
            self.rejected_balls.append(convert.ns_from_stamp(msg.header.stamp))  # answered all the same
            self.sync.release()
            return
        ns = convert.ns_from_stamp(msg.header.stamp)
        self.balls.append((ns, (ns, b.x, b.y, b.vx, b.vy)))
        self.sync.release()

    def on_prediction(self, msg) -> None:
        ns = convert.ns_from_stamp(msg.header.stamp)
        pts = np.array([(p.pose.position.x, p.pose.position.y) for p in msg.poses], dtype=float).reshape(-1, 2)
        if len(pts) and np.all(np.isfinite(pts)):
            self.predictions.append((ns, (ns, pts)))
        self.answers.append((ns, len(pts) == 0))
        self.sync.release()

    def on_opponents(self, msg) -> None:
        self.opponent_frames.append((convert.ns_from_stamp(msg.header.stamp), convert.positions(msg.poses)))
        self.sync.release()

    @property
    def opponents_ns(self) -> int | None:
        """Stamp of the newest opponents' frame (None before the first)."""
        return self.opponent_frames[-1][0] if self.opponent_frames else None

    def _inputs_here(self, ns: int) -> bool:
        """sync_wait: the opponents' frame `ns` and the ball filter's answer to it (its prediction,
        and for a non-empty one the state) have arrived."""
        if self.opponents_ns is None or self.opponents_ns < ns:
            return False
        for stamp, empty in self.answers:
            if stamp == ns:
                return empty or any(b == ns for b, _ in self.balls) or ns in self.rejected_balls
        return any(stamp > ns for stamp, _ in self.answers)  # the filter skipped this frame (and logged why)

    # --- one frame ------------------------------------------------------------------------------
    def ball_path(self, ns: int) -> np.ndarray | None:
        """The ball's future positions on t = k DT, k = 0..K, from the newest state and prediction at or
        before frame `ns`."""
        ball = at_or_before(self.balls, ns)
        if ball is None or ns - ball[0] > self.p.ball_timeout * NS:
            return None
        _, bx, by, _, _ = ball
        K = round(self.p.horizon / DT)
        prediction = at_or_before(self.predictions, ns)
        if prediction is None or prediction[0] != ball[0]:
            return np.tile([bx, by], (K + 1, 1))
        pts = np.vstack([[bx, by], prediction[1]])
        if len(pts) < K + 1:
            pts = np.vstack([pts, np.tile(pts[-1], (K + 1 - len(pts), 1))])
        return pts[: K + 1]

    def on_frame(self, msg) -> None:
        """One camera frame: plan it now, or once its other inputs are here (sync_wait)."""
        self.sync.tick(msg)

    def _plan(self, msg) -> None:
        ns = convert.ns_from_stamp(msg.header.stamp)
        self.first_ns = ns if self.first_ns is None else self.first_ns
        poses = {i: q.as_tuple() for i, q in enumerate(convert.poses_from_array(msg)) if q.valid}
        path = self.ball_path(ns)
        if path is None:
            plan = team_plan.formation(poses, self.team, self.p.goalie_id)
        else:
            opponents = at_or_before(self.opponent_frames, ns, np.zeros((0, 2)))
            plan = team_plan.plan_frame(poses, path, opponents, self.weights, self.prob, self.team_params,
                                        self.selector)
        for i, target in plan.targets.items():
            if isinstance(target, np.ndarray):  # a trajectory f(k DT), stamped from this frame on
                # Only its knots: deserialising a 61-pose Path cost each controller 1.6 ms of CPU a frame.
                k = convert.trajectory_knots(target, self.p.target_tolerance)
                stamps = [ns + int(j) * NS // 30 for j in k]
                self.pub_target[i].publish(convert.path_from_poses(ns, [tuple(target[j]) for j in k], stamps))
            else:
                self.publish_target(i, ns, target)
        if path is not None:
            self.publish_decision(msg.header, plan.candidates, plan.chosen, ns)

    def destroy_node(self):
        self.sync.log_counts()  # bench/match_repeat.py reads it: a timeout may change the run
        return super().destroy_node()

    def publish_target(self, robot_id: int, ns: int, target) -> None:
        self.pub_target[robot_id].publish(convert.path_from_poses(ns, [target]))

    def publish_decision(self, header, cands, chosen, ns) -> None:
        values = action_values(cands)
        arr = DiagnosticArray(header=header)
        for k, (c, v) in enumerate(zip(cands, values)):
            name = f"{c.attacker} shoot" if c.action == "shoot" else f"{c.attacker} pass to {c.receiver}"
            arr.status.append(convert.diagnostic_status(
                f"candidate {name}", "selected" if k == chosen else "",
                {"attacker": c.attacker, "action": c.action, "receiver": "" if c.receiver is None else c.receiver,
                 "pr_pass": "" if c.pr_pass is None else f"{c.pr_pass:.4f}", "pr_shoot": f"{c.pr_shoot:.4f}",
                 "t_hat": f"{c.t_hat:.4f}", "value": f"{v:.4f}", "theta_star": f"{c.theta_star:.4f}"}))
        elapsed = max((ns - self.first_ns) / NS, 1e-9)
        sel = cands[chosen] if chosen is not None else None
        arr.status.append(convert.diagnostic_status("selection", "none" if sel is None else sel.action, {
            "active": "" if sel is None else sel.attacker, "action": "" if sel is None else sel.action,
            "receiver": "" if sel is None or sel.receiver is None else sel.receiver,
            "value": f"{values[chosen]:.4f}" if sel else "0", "candidates": len(cands),
            "switches": self.selector.switches, "switches_per_s": f"{self.selector.switches / elapsed:.3f}"}))
        self.pub_decision.publish(arr)


def main(args=None):
    return run(TeamNode, "team", DESCRIPTION, PARAMS, args)


if __name__ == "__main__":
    raise SystemExit(main())
