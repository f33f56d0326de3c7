"""Quick matches without ROS: the team's pure core against the scripted opponent, for tuning.

    python bench/quick_match.py [--minutes 10] [--seeds 1-16] [--jobs 2] [--selectors paper,always_shoot,pass_nearest]
                                [--team k=v ...] [--prob k=v ...] [--ctrl k=v ...] [--opponent mix]
                                [--png docs/img/bench_quick_match.png] [--plot-goals /tmp/goals.png] [--outcomes]
                                [--outcomes-csv runs/shots.csv] [--kick 2.0 [--kick-by active]]
    python bench/quick_match.py --from-output RUN.txt [RUN2.txt ...] [--png ...]

The same pybullet world, referee, scripted opponent and pure functions as the
graph (team_plan.plan_frame, motion.control_step, ball_filter.predict_trajectory),
but with the true poses and ball instead of vision and the ball filter, in one
process: about 10x faster than bench/match.py. The commands of a frame act 4
physics steps (17 ms) later and, as through the 20 Hz radio, only 2 frames in 3
send new ones. Its figures are for choosing team-play changes quickly; the
whole graph is bench/match.py's. One match is chaotic (a different choice in
one frame gives a different match): read the mean goal difference over many
seeds and its standard error, which the last table prints. --from-output
plays nothing: it reads the per-match tables that earlier runs printed
(saved output) and prints their totals and chart together; a file without
them is read from its finished-match progress lines (a saved stderr, under a
`# at COMMIT: command` header that gives --minutes). Ctrl-C or SIGTERM stops
a run and it prints the tables of the matches it has finished.
--outcomes also prints, per selector, the predicted Pr_pass and Pr_shoot of the
passes and shots the active robot carried out against what became of them
(received, kept by the team, scored; match_stats.decision_outcomes): the data
for calibrating the heuristics' parameters.
--kick asks what if: the paper's robots push the ball, ours too, and a push
is a dribble (a robot driving at 1 m/s sends the ball off at about 1.2 m/s,
the ball slows by 0.4 m/s^2, and the robot catches it up). With --kick S our
robots whose target is the ball's path (the active robot, the pressers, and
the goalie when it clears; or only the active one, --kick-by active) get a
kicker at each end: when the ball touches an end within 40 deg of the robot's axis
and that end points within 30 deg of the robot's theta*, the ball leaves
at S m/s along that end's direction (at most one kick per robot per
0.5 s), checked on the frames that plan (two in three). The opponent has
none. Only this bench has it; the graph does not.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import re
import signal
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from common import finish_goal_chart, parse_value, progress, pyplot, table  # noqa: I001

from cmsoccer_control.ball_filter import predict_trajectory
from cmsoccer_control.motion import ControlParams, control_step, obstacle_input
from cmsoccer_control.team_plan import DT, TeamParams, plan_frame
from cmsoccer_control.team_play import (HysteresisSelector, ProbabilityParams, lane_gaps, pass_back, shoot_direction,
                                        shot_features)
from cmsoccer_control.weights import load_weights
from cmsoccer_msgs_py.field import (BALL_RADIUS, HALF_LENGTH, HALF_WIDTH, ROBOT_RADIUS, ROBOTS_PER_TEAM,
                                    goal_attacked_by, other_team)
from cmsoccer_msgs_py.paths import config_file
from cmsoccer_sim import match_stats, opponents, referee
from cmsoccer_sim.world import World, WorldParams

# --outcomes-csv: a shot's open width w (rad) and distance to the goal centre D (m); a pass's length,
# the smallest lane gap of an opponent between ball and receiver (inf: none; team_play.lane_gaps),
# how much farther from the goal the receiver is (team_play.pass_back; negative: forward), and the
# nearest opponent's distance to the ball and to the receiver (m), and the receiver's time (s) that its
# Pr_pass took (team_play.Candidate.receiver_time); a last column, lane_gaps, lists every lane gap
# (space-separated), what pr_fit.fit_pr_pass needs for pr_pass's p_clear.
# What the ball did after it left the releasing robot (match_stats.flight), for every action: the s
# to the next touch (0: it began before the ball left; inf: none within 3 s, or the ball was placed
# first), the m between where the ball left and where it was then, and for a pass the angle (deg)
# between that displacement and the direction from the ball to the receiver at the release touch.
# next_goal: the s from the release touch to our next goal, if it comes before theirs (else inf;
# match_stats.next_goal), the label of bench/fit_pr_shoot.py --horizon.
OUTCOME_FEATURES = ("width", "distance", "length", "lane_gap", "back", "ball_press", "receiver_press",
                    "receiver_time", "after", "travel", "aim_error", "next_goal")
DEFAULT_MINUTES = 10.0  # sim minutes per match
APPLY_STEP = 4      # physics steps (of 8 per frame) before a frame's commands act
KICK_RECHARGE = 0.5  # s between two kicks of one robot (--kick)
KICK_REACH = 0.01    # m of gap between robot and ball within which the kicker reaches it
KICK_FACE = math.radians(40.0)   # the kicker's half-width: the ball's bearing off the robot's axis
KICK_AIM = math.radians(30.0)    # a robot kicks only when that end points this close to its theta*
OBSTACLE_LEAD = 0.5  # s, the motion controller's default obstacle_lead (--ctrl obstacle_lead=...)


def kick_velocity(pose, ball, theta_star: float, speed: float):
    """A kicker (not the paper's: its robots push): the ball's new (vx, vy), `speed` m/s along
    the robot's axis out of the end the ball touches, if it touches one of the robot's ends (a
    differential drive runs both ways, so it has a kicker at each) within KICK_FACE of the axis,
    and that end points within KICK_AIM of theta*; else None."""
    x, y, phi = pose
    dx, dy = ball[0] - x, ball[1] - y
    if math.hypot(dx, dy) > ROBOT_RADIUS + BALL_RADIUS + KICK_REACH:
        return None
    bearing = math.atan2(dy, dx)
    end = phi if math.cos(bearing - phi) >= 0.0 else phi + math.pi
    if abs(math.remainder(bearing - end, 2 * math.pi)) > KICK_FACE:
        return None
    if abs(math.remainder(theta_star - end, 2 * math.pi)) > KICK_AIM:
        return None
    return speed * math.cos(end), speed * math.sin(end)


def play(selector: str, seconds: float, seed: int, team_kw: dict, opponent: str = "mix",
         opponent_speed: float = 0.6, ctrl_kw: dict | None = None, prob_kw: dict | None = None,
         kick: float = 0.0, kick_by: str = "chasers") -> dict:
    rng = np.random.default_rng(seed)
    kicked_at = {}   # robot id -> t of its last kick (the kicker's recharge)
    kicks = 0
    world = World(WorldParams())
    ours, theirs = "yellow", other_team("yellow")
    weights = load_weights(config_file("motion_weights.yaml"))
    ctrl_kw = dict(ctrl_kw or {})
    obstacle_lead = float(ctrl_kw.pop("obstacle_lead", OBSTACLE_LEAD))
    velocity_obstacles = bool(ctrl_kw.pop("velocity_obstacles", False))
    ctrl = ControlParams(weights=weights, field=(HALF_LENGTH, HALF_WIDTH), **ctrl_kw)
    team_kw = dict(team_kw)
    paper = HysteresisSelector(float(team_kw.pop("hysteresis", 0.10)))
    tp = TeamParams(team=ours, selector=selector, **team_kw)
    prob = ProbabilityParams.from_dict(prob_kw)
    ref = referee.Referee(referee.RefereeParams())
    goal = goal_attacked_by(ours)
    steps = max(1, round(DT / world.params.physics_dt))

    def kickoff():
        for team in (ours, theirs):
            for i in range(ROBOTS_PER_TEAM):
                world.place_robot(team, i, *referee.kickoff_pose(team, i))
        # a seeded nudge so that seeds differ (the graph's seeds differ through noise and timing)
        world.place_ball(float(rng.uniform(-0.02, 0.02)), float(rng.uniform(-0.02, 0.02)))

    kickoff()
    home = {i: referee.kickoff_pose(theirs, i) for i in range(ROBOTS_PER_TEAM)}
    n_frames = int(round(seconds / DT))
    t_log, ball_log = np.zeros(n_frames), np.zeros((n_frames, 2))
    robots_log = {ours: np.zeros((n_frames, ROBOTS_PER_TEAM, 2)), theirs: np.zeros((n_frames, ROBOTS_PER_TEAM, 2))}
    pending: dict = {}
    goals: list = []
    placed: list = []   # times at which the referee placed the ball (kickoff, unstick): flights end there
    roles_log: list = []
    actions: dict = {}
    decisions: list = []   # the chosen action of every planning frame (match_stats.Decision)
    receiver_time: dict = {}   # decision t -> the chosen pass's receiver time (s)
    roles_now = "-" * ROBOTS_PER_TEAM
    t_wall = time.monotonic()
    for k in range(n_frames):
        t = k * DT
        poses = {i: world.robot_pose(ours, i) for i in range(ROBOTS_PER_TEAM)}
        opp = {i: world.robot_pose(theirs, i) for i in range(ROBOTS_PER_TEAM)}
        bx, by, bvx, bvy = world.ball_state()
        t_log[k], ball_log[k] = t, (bx, by)
        roles_log.append(roles_now)
        for i in range(ROBOTS_PER_TEAM):
            robots_log[ours][k, i], robots_log[theirs][k, i] = poses[i][:2], opp[i][:2]
        running = ref.phase == referee.RUNNING
        opp_xy = np.array([q[:2] for q in opp.values()])
        if running and k % 3 != 2:  # the radio's 20 Hz: two frames in three send
            path = np.vstack([[bx, by], predict_trajectory(bx, by, bvx, bvy, tp.horizon, DT)])
            plan = plan_frame(poses, path, opp_xy, weights, prob, tp, paper)
            if kick > 0.0:
                active = None if plan.chosen is None else plan.candidates[plan.chosen].attacker
                for i, target in plan.targets.items():
                    if not isinstance(target, np.ndarray) or t - kicked_at.get(i, -1e9) < KICK_RECHARGE:
                        continue
                    if kick_by == "active" and i != active:
                        continue
                    v = kick_velocity(poses[i], (bx, by), float(target[0, 2]), kick)
                    if v is not None:   # two kickers at one ball in a frame: the later one's kick stands
                        world.place_ball(bx, by, *v)
                        kicked_at[i] = t
                        kicks += 1
            roles_now = "".join(plan.roles.get(i, "-")[0] for i in range(ROBOTS_PER_TEAM))
            if plan.chosen is not None:
                c = plan.candidates[plan.chosen]
                kind = c.action if math.cos(c.theta_star) >= 0 else c.action + " back"
                actions[kind] = actions.get(kind, 0) + 1
                decisions.append(match_stats.Decision(t, c.attacker, c.action, c.receiver,
                                                      c.pr_shoot if c.pr_pass is None else c.pr_pass))
                receiver_time[t] = c.receiver_time
            pending = {}
            keys = list(world.robots)   # every robot's position and velocity, read once a frame
            xy = np.array([world.robot_pose(*key)[:2] for key in keys])
            vel = np.array([world.robot_velocity(*key)[:2] for key in keys])
            for i, target in plan.targets.items():
                others = np.array([key != (ours, i) for key in keys])
                obstacles = obstacle_input(poses[i], xy[others], vel[others], ctrl.v_max, obstacle_lead,
                                           velocity_obstacles)
                out = control_step(poses[i], target, obstacles, ctrl)
                pending[i] = (out.v_l, out.v_r)
        cmds = opponents.policy_commands(opponent, theirs, opp, (bx, by), opponent_speed, ctrl.wheel_base, home)
        for i, (vl, vr) in cmds.items():
            world.set_wheels(theirs, i, vl if running else 0.0, vr if running else 0.0)
        if not running:
            for i in range(ROBOTS_PER_TEAM):
                world.set_wheels(ours, i, 0.0, 0.0)
        for s in range(steps):
            if s == APPLY_STEP and running:
                for i, (vl, vr) in pending.items():
                    world.set_wheels(ours, i, vl, vr)
            world.step()
        bx, by, _, _ = world.ball_state()
        for action in ref.update(t + DT, bx, by):
            if action == "goal":
                goals.append((k, ref.last_scorer))
            if action == "kickoff":
                kickoff()
                pending = {}
                placed.append(t + DT)
            elif action == "unstick":
                robots = [world.robot_pose(*key)[:2] for key in world.robots]
                world.place_ball(*referee.free_point((bx, by), robots))
                placed.append(t + DT)
        if k % 1800 == 0 and k:
            progress(f"{selector} seed {seed}: {t / 60:.0f} min, yellow {ref.score['yellow']} - "
                     f"blue {ref.score['blue']} ({time.monotonic() - t_wall:.0f} s wall)")
    world.close()
    ts = match_stats.touches(t_log, ball_log, robots_log)   # once, for both
    st = match_stats.match_stats(t_log, ball_log, robots_log, ts=ts)
    scored = [(k + 1) * DT for k, team in goals if team == ours]
    conceded = [(k + 1) * DT for k, team in goals if team != ours]
    outcomes = []
    for d, result, i in match_stats.decision_outcomes(ts, decisions, ours, scored, with_release=True):
        # The features of the action (--outcomes-csv), from its decision frame's log: a shot's that
        # its Pr_shoot came from; a pass's geometry (its Pr_pass also holds the receiver's time).
        k = int(round(d.t / DT))
        ball, opp_k = ball_log[k], robots_log[theirs][k]
        f = dict.fromkeys(OUTCOME_FEATURES, math.nan)
        f["lane_gaps"] = []
        if d.action == "shoot":
            aim = shoot_direction(ball, goal, opp_k, robot_radius=prob.opponent_radius)
            f["width"], f["distance"] = shot_features(ball, goal, aim)
        else:
            recv = robots_log[ours][k, d.receiver]
            gaps = lane_gaps(ball, recv, opp_k, prob.opponent_radius)
            f.update(length=float(np.hypot(*(recv - ball))), lane_gap=min(gaps, default=math.inf),
                     lane_gaps=gaps, receiver_time=receiver_time.get(d.t, math.nan), back=pass_back(ball, recv, goal),
                     ball_press=float(np.min(np.hypot(*(opp_k - ball).T))),
                     receiver_press=float(np.min(np.hypot(*(opp_k - recv).T))))
        f["next_goal"] = match_stats.next_goal(ts[i].t, scored, conceded)
        f["after"], f["travel"], heading = match_stats.flight(t_log, ball_log, robots_log, ts, i, cuts=placed)
        if d.action == "pass" and math.isfinite(heading):
            k0 = min(int(round(ts[i].t / DT)), n_frames - 1)
            to_recv = robots_log[ours][k0, d.receiver] - ball_log[k0]
            f["aim_error"] = math.degrees(abs(math.remainder(heading - math.atan2(to_recv[1], to_recv[0]),
                                                             2.0 * math.pi)))
        outcomes.append((d.action, d.pr, result, f))
    return dict(selector=selector, seed=seed, score=dict(ref.score), stats=st, duration=seconds,
                wall=time.monotonic() - t_wall, kicks=kicks, goals=goals, log=(t_log, ball_log, robots_log),
                roles=roles_log, actions=actions, outcomes=outcomes)


def plot_goals(r: dict, path, before: float = 4.0, most: int = 6) -> None:
    """The last `before` seconds before each goal (up to `most`): ball and every robot's track."""
    t_log, ball_log, robots_log = r["log"]
    goals = r["goals"][:most]
    if not goals:
        return
    plt = pyplot()
    cols = min(3, len(goals))
    rows = (len(goals) + cols - 1) // cols
    fig, axs = plt.subplots(rows, cols, figsize=(5 * cols, 3 * rows), squeeze=False)
    n = int(before / DT)
    for ax, (k, scorer) in zip(axs.flat, goals):
        a = max(0, k - n)
        ax.plot(ball_log[a:k + 1, 0], ball_log[a:k + 1, 1], "k-", lw=2)
        for team, col in (("yellow", "goldenrod"), ("blue", "royalblue")):
            for i in range(ROBOTS_PER_TEAM):
                xy = robots_log[team][a:k + 1, i]
                ax.plot(xy[:, 0], xy[:, 1], "-", color=col, lw=1)
                ax.plot(*xy[-1], "o", color=col, ms=7)
                ax.annotate(str(i), xy[-1], fontsize=7)
        ax.set_xlim(-HALF_LENGTH, HALF_LENGTH)
        ax.set_ylim(-HALF_WIDTH, HALF_WIDTH)
        ax.set_aspect("equal")
        ax.set_title(f"t={t_log[k]:.1f} s, goal for {scorer}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    progress(f"wrote {path}")


def print_outcomes(results, sels) -> None:
    """Predicted against observed for the actions carried out (match_stats.decision_outcomes):
    Pr_pass against the passes the receiver got (and the team kept), Pr_shoot against the
    shots that scored."""
    for sel in sels:
        out = [o for r in results if r["selector"] == sel for o in r["outcomes"]]
        passes = [(p, res) for action, p, res, *_ in out if action == "pass"]
        shots = [(p, res) for action, p, res, *_ in out if action == "shoot"]
        counts = ", ".join(f"{k} {sum(res == k for _, res in passes)}" for k in match_stats.PASS_RESULTS)
        print(f"\n{sel}: {len(passes)} passes carried out ({counts}), {len(shots)} shots "
              f"({sum(res == 'scored' for _, res in shots)} scored)\n")
        kept = match_stats.calibration([(p, res in ("received", "team-mate")) for p, res in passes])
        rows = [[f"{lo:.1f}-{hi:.1f}", n, f"{m:.2f}", f"{o:.2f}", f"{k[4]:.2f}"]
                for (lo, hi, n, m, o), k in zip(match_stats.calibration([(p, res == "received") for p, res in passes]),
                                                kept) if n]
        print(table(["Pr_pass", "passes", "mean Pr_pass", "received", "kept by the team"], rows))
        rows = [[f"{lo:.1f}-{hi:.1f}", n, f"{m:.2f}", f"{o:.2f}"]
                for lo, hi, n, m, o in match_stats.calibration([(p, res == "scored") for p, res in shots]) if n]
        print()
        print(table(["Pr_shoot", "shots", "mean Pr_shoot", "scored"], rows))


def write_outcomes_csv(path, results) -> None:
    """One row per carried-out action of every match (see --outcomes), with its features
    (OUTCOME_FEATURES; nan where they do not apply) and, last, a pass's lane gaps."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["selector", "seed", "action", "pr", "result", *OUTCOME_FEATURES, "lane_gaps"])
        for r in results:
            for action, p, res, feat in r["outcomes"]:
                w.writerow([r["selector"], r["seed"], action, f"{p:.4f}", res,
                            *(f"{feat[k]:.6g}" for k in OUTCOME_FEATURES),
                            " ".join(f"{g:.6g}" for g in feat["lane_gaps"])])
    progress(f"wrote {path}")


def seed_list(text: str) -> list[int]:
    """'1,2,5' or '1-16' (or a mix: '1-4,9')."""
    out = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi) + 1)) if hi else [int(lo)]
    return out


def per_10_min(r: dict) -> float:
    """A match's goal difference (ours - theirs) per 10 minutes."""
    return (r["score"]["yellow"] - r["score"]["blue"]) * 600 / r["duration"]


def mean_se(xs) -> tuple[float, float]:
    """Mean and standard error of the mean (nan for a single value)."""
    xs = list(xs)
    se = statistics.stdev(xs) / math.sqrt(len(xs)) if len(xs) > 1 else math.nan
    return statistics.fmean(xs), se


def selector_totals(results, sels) -> list[dict]:
    """Per selector: matches n, goals for gf and against ga, and the mean goal difference per 10
    minutes with its standard error."""
    totals = []
    for sel in sels:
        mine = [r for r in results if r["selector"] == sel]
        mean, se = mean_se(per_10_min(r) for r in mine)
        totals.append(dict(selector=sel, n=len(mine), gf=sum(r["score"]["yellow"] for r in mine),
                           ga=sum(r["score"]["blue"] for r in mine), mean=mean, se=se))
    return totals


def _one(args) -> dict:
    sel, seconds, seed, team_kw, opponent, ctrl_kw, prob_kw, plot, kick, kick_by = args
    r = play(sel, seconds, seed, team_kw, opponent, ctrl_kw=ctrl_kw, prob_kw=prob_kw, kick=kick, kick_by=kick_by)
    if plot:
        plot_goals(r, plot.replace(".png", f"_{sel}_{seed}.png"))
    del r["log"], r["roles"]  # big; the parent needs the figures only
    n_act = max(1, sum(r["actions"].values()))
    mix = ", ".join(f"{k} {v / n_act:.0%}" for k, v in sorted(r["actions"].items()))
    progress(f"{sel} seed {seed}: {r['score']['yellow']}-{r['score']['blue']} in {r['wall']:.0f} s wall; "
             f"chosen: {mix}" + (f"; {r['kicks']} kicks" if kick else ""))
    return r


# a finished match's progress line (`_one`): "[hh:mm:ss] paper seed 641: 2-3 in 53 s wall; chosen: ..."
PROGRESS_LINE = re.compile(r"^\[[0-9:]+\] (\w+) seed (\d+): (\d+)-(\d+) in ([0-9.]+) s wall")


def rows_from_progress(text: str) -> list:
    """The per-match rows of a run's finished-match progress lines: selector, seed, the score and
    the wall seconds; the columns those lines do not carry are empty."""
    rows = []
    for line in text.splitlines():
        m = PROGRESS_LINE.match(line.strip())
        if m:
            sel, seed, gf, ga, wall = m.groups()
            rows.append([sel, seed, gf, ga, "", "", "", "", "", "", "", wall])
    return rows


def play_all(jobs: list, workers: int = 1, one=None, context=None) -> tuple[list, list]:
    """Play `jobs` with `one` (default `_one`) on `workers` processes, keeping what finishes.

    A job that raises is logged and the others go on. Ctrl-C (or SIGTERM, which `main` turns
    into it) stops the run: the jobs finished by then are kept, the running ones are ended, so
    that a long run stopped early still prints its tables. Returns (the finished jobs' results,
    in job order; [(index, error)] of the jobs that raised); the rest were not played.
    `context`: the pool's multiprocessing context (default: the platform's)."""
    one = _one if one is None else one
    done: dict = {}
    failed: list = []

    def fail(i: int, e: BaseException) -> None:
        failed.append((i, f"{type(e).__name__}: {e}"))
        progress(f"match {i + 1} of {len(jobs)} failed, the others go on: {failed[-1][1]}")

    if workers <= 1:
        try:
            for i, job in enumerate(jobs):
                try:
                    done[i] = one(job)
                except Exception as e:            # noqa: BLE001 (one bad match must not lose the others)
                    fail(i, e)
        except KeyboardInterrupt:
            pass
        return [done[i] for i in sorted(done)], failed
    pool = ProcessPoolExecutor(workers, mp_context=context)
    futures = [pool.submit(one, job) for job in jobs]
    try:
        for i, f in enumerate(futures):
            try:
                done[i] = f.result()
            except Exception as e:                # noqa: BLE001
                fail(i, e)
    except KeyboardInterrupt:
        seen = set(done) | {k for k, _ in failed}
        for i, f in enumerate(futures):
            if i in seen or not f.done() or f.cancelled():
                continue
            if f.exception() is None:
                done[i] = f.result()
            elif not isinstance(f.exception(), KeyboardInterrupt):   # interrupted: not played
                fail(i, f.exception())
        # the matches still running would hold the process until they end (minutes): end them
        for proc in list((getattr(pool, "_processes", None) or {}).values()):
            proc.kill()                           # not SIGTERM: they inherit main's handler of it
    finally:
        pool.shutdown(wait=False, cancel_futures=True)
    return [done[i] for i in sorted(done)], failed


def _stop(signum, frame):
    raise KeyboardInterrupt


def command_minutes(text: str):
    """The match length (min) of the quick_match command in a saved file's `# ...` header: its
    --minutes (`--minutes 5` or `--minutes=5`), or the default without one; None with no command."""
    m = re.search(r"^#.*quick_match\.py(.*)$", text, re.M)
    if m is None:
        return None
    flag = re.search(r"--minutes[= ]([0-9.]+)", m.group(1))
    return float(flag.group(1)) if flag else DEFAULT_MINUTES


def rows_from_output(paths) -> tuple[list, list, float]:
    """The per-match rows earlier runs printed (their first table), the scores in them as results,
    and the match length (s) they state; files of different match lengths, or the same
    (selector, seed) twice, are refused.

    A run stopped before its tables (older runs printed them only at the end) is read from its
    progress lines, the saved stderr: a file with no per-match table but finished-match progress
    lines gives those matches, with the match length of the command its header states
    (`# at COMMIT: python bench/quick_match.py --minutes M ...`, `command_minutes`)."""
    rows, results, minutes = [], [], set()
    for path in paths:
        text = open(path).read()
        stated = re.search(r"^([0-9.]+) sim minutes per match", text, re.M)
        length = float(stated.group(1)) if stated else None
        found = []
        for line in text.splitlines():
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) == 12 and cells[1].isdigit():
                found.append(cells)
        if not found:
            found = rows_from_progress(text)
            if length is None:
                length = command_minutes(text)
        if length is None:
            raise SystemExit(f"{path}: no '... sim minutes per match' line (not a finished quick_match run), "
                             "nor a '# ... quick_match.py ...' command header")
        minutes.add(length)
        for cells in found:
            rows.append(cells)
            results.append(dict(selector=cells[0], seed=int(cells[1]),
                                score={"yellow": int(cells[2]), "blue": int(cells[3])}))
    if len(minutes) != 1:
        raise SystemExit(f"the files state different match lengths: {sorted(minutes)} min")
    keys = [(r["selector"], r["seed"]) for r in results]
    if len(set(keys)) != len(keys):
        raise SystemExit("the same (selector, seed) appears twice in the files")
    if not results:
        raise SystemExit(f"no per-match rows in {', '.join(paths)}")
    duration = minutes.pop() * 60.0
    for r, cells in zip(results, rows):
        r["duration"] = duration
        if cells[4] == "":                        # a progress line's row: its diff per 10 min
            cells[4] = f"{per_10_min(r):+.1f}"
    return rows, results, duration


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=DEFAULT_MINUTES)
    ap.add_argument("--seeds", default="1", help="e.g. 1,2,3 or 1-16")
    ap.add_argument("--jobs", type=int, default=1, help="matches played at once (processes)")
    ap.add_argument("--selectors", default="paper,always_shoot,pass_nearest")
    ap.add_argument("--opponent", default="mix")
    ap.add_argument("--plot-goals", default="", help="PNG path: the seconds before the first goals")
    ap.add_argument("--png", default="", help="bar chart of the totals (e.g. docs/img/bench_quick_match.png)")
    ap.add_argument("--from-output", nargs="+", default=[], metavar="FILE",
                    help="play nothing: the totals (and --png) from the per-match tables these earlier runs printed")
    ap.add_argument("--outcomes", action="store_true",
                    help="also print Pr_pass and Pr_shoot against what became of the passes and shots carried out")
    ap.add_argument("--outcomes-csv", default="", metavar="FILE",
                    help="write every carried-out action (selector, seed, action, pr, result and "
                         "OUTCOME_FEATURES) to FILE, the input of bench/fit_pr_shoot.py and bench/pass_outcomes.py")
    ap.add_argument("--kick", type=float, default=0.0, metavar="M_PER_S",
                    help="what if our robots had a kicker (the paper's did not): kick speed, m/s (see above)")
    ap.add_argument("--kick-by", choices=("chasers", "active"), default="chasers",
                    help="with --kick: every robot whose target is the ball's path kicks (the active robot, "
                         "the pressers, the goalie clearing), or the active robot alone (none while the ball "
                         "is in our defense area, where the active robot waits)")
    ap.add_argument("--team", nargs="+", action="extend", default=[], help="TeamParams overrides k=v (repeatable)")
    ap.add_argument("--prob", nargs="+", action="extend", default=[],
                    help="ProbabilityParams overrides k=v (repeatable)")
    ap.add_argument("--ctrl", nargs="+", action="extend", default=[], help="ControlParams overrides k=v (repeatable)")
    a = ap.parse_args()
    if a.kick < 0.0:
        ap.error("--kick is a speed in m/s: 0 (no kicker) or more")
    team_kw = {k: parse_value(v) for k, v in (kv.split("=", 1) for kv in a.team)}
    ctrl_kw = {k: parse_value(v) for k, v in (kv.split("=", 1) for kv in a.ctrl)}
    prob_kw = {k: parse_value(v) for k, v in (kv.split("=", 1) for kv in a.prob)}
    known = {f.name for f in dataclasses.fields(TeamParams)} - {"team", "selector"} | {"hysteresis"}
    if set(team_kw) - known:
        raise SystemExit(f"unknown --team keys {sorted(set(team_kw) - known)}; known {sorted(known)}")
    seeds, sels = seed_list(a.seeds), a.selectors.split(",")
    incomplete = False
    if a.from_output:
        rows, results, duration = rows_from_output(a.from_output)
        a.minutes = duration / 60.0
        sels = list(dict.fromkeys(r["selector"] for r in results))
        seeds = sorted({r["seed"] for r in results})
    else:
        jobs = [(sel, a.minutes * 60, seed, team_kw, a.opponent, ctrl_kw, prob_kw, a.plot_goals, a.kick, a.kick_by)
                for sel in sels for seed in seeds]
        signal.signal(signal.SIGTERM, _stop)
        results, failed = play_all(jobs, a.jobs)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)   # a second SIGTERM ends the printing
        unplayed = len(jobs) - len(results) - len(failed)
        incomplete = bool(unplayed or failed)
        for i, err in failed:
            print(f"FAILED: {jobs[i][0]} seed {jobs[i][2]}: {err}")
        if unplayed:
            progress(f"STOPPED: {len(results)} of {len(jobs)} matches finished; the tables below are theirs")
            print(f"STOPPED: {len(results)} of {len(jobs)} matches finished, {unplayed} not played")
        if not results:
            raise SystemExit("no match finished")
        rows = []
        for r in results:
            st, gf, ga = r["stats"], r["score"]["yellow"], r["score"]["blue"]
            rows.append([r["selector"], r["seed"], gf, ga, f"{per_10_min(r):+.1f}",
                         st.passes["yellow"], st.passes_completed["yellow"], st.shots["yellow"], st.shots["blue"],
                         f"{st.possession['yellow']:.0%}", f"{st.possession['blue']:.0%}", f"{r['wall']:.0f}"])
    totals = selector_totals(results, sels)
    print(f"\n{a.minutes:g} sim minutes per match, quick (no ROS, true state), opponent {a.opponent!r}\n")
    print(table(["selector", "seed", "for", "against", "diff/10min", "passes", "completed", "shots",
                 "shots against", "poss.", "opp. poss.", "wall s"], rows))
    print()
    print(table(["selector", "matches", "goals for", "against", "diff / 10 min (mean +- s.e.)"],
                [[t["selector"], t["n"], t["gf"], t["ga"], f"{t['mean']:+.2f} +- {t['se']:.2f}"] for t in totals]))
    if a.outcomes and not a.from_output:
        print_outcomes(results, sels)
    if a.outcomes_csv and not a.from_output:
        write_outcomes_csv(a.outcomes_csv, results)
    if a.png:
        plt = pyplot()
        fig, ax = plt.subplots(figsize=(6, 3.2))
        x = range(len(totals))
        ax.bar(x, [t["mean"] for t in totals], yerr=[t["se"] for t in totals], capsize=6, color="goldenrod")
        finish_goal_chart(fig, ax, x, [t["selector"] for t in totals],
                          f"quick matches: {len(seeds)} x {a.minutes:g} min per selector vs '{a.opponent}'", a.png)
    if incomplete:
        raise SystemExit(1)          # stopped or a match failed: the tables above are of the rest


if __name__ == "__main__":
    main()
