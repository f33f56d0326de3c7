"""The simulator's faults: camera noise, a missing ball, dropped frames, camera delay, presets.

The pure parts (cmsoccer_sim/faults.py) with numpy alone; then the real
SimNode in an in-process executor, the frames it publishes read back through
the vision's own detector.
"""
from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType

from cmsoccer_control.vision import detect
from cmsoccer_msgs_py import convert
from cmsoccer_sim import faults, referee
from cmsoccer_sim.sim_node import SimNode
from cmsoccer_sim.world import World, WorldParams, yaw_of
from test_sim import run_sim, sim_params

NS = convert.NS
REALISTIC = faults.PRESETS["realistic"]


# ------------------------------------------------------------------ pure

def draws(seed, n_frames, f, n_robots=10):
    rng = np.random.default_rng(seed)
    return [faults.draw_frame(rng, n_robots, f) for _ in range(n_frames)]


def test_noise_has_the_asked_standard_deviation_and_no_bias():
    f = faults.CameraFaults(noise_xy=0.0015, noise_phi=0.01)
    d = draws(1, 2000, f)
    off = np.stack([x.robot_offsets for x in d]).reshape(-1, 3)      # 20000 robot samples
    ball = np.stack([x.ball_offset for x in d])
    # 20000 samples: the std is within 2 % (4 sigma), the mean within 4 sigma / sqrt(n).
    assert np.allclose(off.std(axis=0), [0.0015, 0.0015, 0.01], rtol=0.02)
    assert np.all(np.abs(off.mean(axis=0)) < 4 * np.array([0.0015, 0.0015, 0.01]) / math.sqrt(len(off)))
    assert abs(np.corrcoef(off[:, 0], off[:, 1])[0, 1]) < 0.03      # independent axes
    assert np.allclose(ball.std(axis=0), 0.0015, rtol=0.07)          # 2000 samples
    assert not any(x.dropped or x.ball_hidden for x in d)


@pytest.mark.parametrize("rate", [0.05, 0.1, 0.3])
def test_ball_missing_and_drop_rates(rate):
    n = 20000
    d = draws(2, n, faults.CameraFaults(ball_missing=rate, drop=rate))
    sigma = math.sqrt(rate * (1 - rate) / n)
    hidden = np.array([x.ball_hidden for x in d])
    dropped = np.array([x.dropped for x in d])
    assert abs(hidden.mean() - rate) < 4 * sigma
    assert abs(dropped.mean() - rate) < 4 * sigma
    assert abs(np.corrcoef(hidden, dropped)[0, 1]) < 0.04             # independent of each other
    longest = max(len(run) for run in "".join("x" if v else "." for v in dropped).split("."))
    assert longest < 12                                               # no clumping: 0.3^12 n ~ 0.01


def test_frame_faults_depend_only_on_the_seed_and_the_frame():
    f = faults.CameraFaults(noise_xy=0.0015, noise_phi=0.01, ball_missing=0.05, drop=0.1)
    a, b, c = draws(7, 300, f), draws(7, 300, f), draws(8, 300, f)
    key = lambda d: [(x.dropped, x.ball_hidden, x.robot_offsets.tobytes(), x.ball_offset.tobytes()) for x in d]
    assert key(a) == key(b)
    assert key(a) != key(c)
    # Every frame draws as much whatever the settings: frame k's drop does not
    # depend on whether noise is on.
    only_drop = draws(7, 300, faults.CameraFaults(drop=0.1))
    assert [x.dropped for x in only_drop] == [x.dropped for x in a]
    ideal = draws(7, 300, faults.CameraFaults())
    assert all(not x.robot_offsets.any() and not x.ball_offset.any() for x in ideal)


def test_displace_moves_and_turns_about_z_only():
    q = lambda phi: [0.0, 0.0, math.sin(phi / 2), math.cos(phi / 2)]
    poses = np.array([[0.1, -0.2, 0.07, *q(0.3)], [1.0, 0.5, 0.07, *q(-3.1)]])
    moved = faults.displace(poses, [[0.001, -0.002, 0.05], [-0.003, 0.0, 0.2]])
    assert np.allclose(moved[:, :3], [[0.101, -0.202, 0.07], [0.997, 0.5, 0.07]])
    assert math.isclose(yaw_of(moved[0, 3:]), 0.35)
    assert math.isclose(yaw_of(moved[1, 3:]), math.remainder(-2.9, 2 * math.pi))
    assert np.allclose(np.linalg.norm(moved[:, 3:], axis=1), 1.0)
    assert np.array_equal(faults.displace(poses, np.zeros((2, 3))), poses)  # ideal: bit for bit
    # A slightly tilted robot keeps its tilt: the turn is about the world z axis.
    tilt = np.array([math.sin(0.01), 0.0, 0.0, math.cos(0.01)])
    turned = faults.displace(np.array([[0, 0, 0, *tilt]]), [[0, 0, 0.5]])[0, 3:]
    assert math.isclose(yaw_of(turned), 0.5, abs_tol=1e-4)
    assert np.allclose(turned, faults.quaternion_multiply(faults.yaw_quaternion(0.5), tilt))


def test_presets_set_the_parameters_left_at_their_ideal_default():
    assert faults.apply_preset("ideal", {}) == faults.IDEAL
    assert faults.apply_preset("realistic", {}) == REALISTIC
    assert REALISTIC == dict(faults.IDEAL, camera_noise_xy=0.0015, camera_noise_phi=0.01, ball_missing=0.05,
                             radio_drop=0.03, camera_delay=0.035)
    # A params file lists every default (0): the preset still applies; a value set on purpose wins.
    given = dict(faults.IDEAL, camera_drop=0.1, radio_drop=0.2)
    assert faults.apply_preset("realistic", given) == dict(REALISTIC, camera_drop=0.1, radio_drop=0.2)
    assert faults.apply_preset("ideal", given) == given
    with pytest.raises(ValueError):
        faults.apply_preset("chaos", {})


def test_noisy_renders_move_the_pictures_not_the_physics():
    """A render with displaced visuals shows the displacement; the bodies and their future stay exact."""
    def world_run(noisy):
        w = World(WorldParams())
        for team in ("yellow", "blue"):
            for i in range(5):
                w.place_robot(team, i, *referee.kickoff_pose(team, i))
        w.place_ball(0.2, 0.1, 0.8, 0.3)
        rng = np.random.default_rng(0)
        traj, seen = [], []
        for k in range(96):
            for key in w.robots:
                w.set_wheels(*key, 0.5 * math.sin(0.1 * k + key[1]), 0.5)
            w.step()
            traj.append([w.robot_pose(*key) for key in w.robots] + [w.ball_state()])
            if noisy and k % 8 == 7:
                robots, ball = w.scene()
                off = np.zeros((10, 3))
                off[0] = [0.004, -0.003, 0.05]  # yellow 0, well above the vision's own error
                off[1:] = rng.normal(0, [0.0015, 0.0015, 0.01], size=(9, 3))
                img = w.render(faults.displace(robots, off), faults.displace(ball, [0.003, 0.002])[0])
                det = detect(img, w.camera)
                x, y, phi = w.robot_pose("yellow", 0)
                bx, by, _, _ = w.ball_state()
                seen.append((det.ours[0].x - x, det.ours[0].y - y, math.remainder(det.ours[0].phi - phi, 2 * math.pi),
                             det.ball[0] - bx, det.ball[1] - by))
                assert detect(w.render(ball=ball, show_ball=False), w.camera).ball is None
        w.close()
        return traj, np.array(seen)

    exact, _ = world_run(False)
    noisy, seen = world_run(True)
    assert noisy == exact                                   # physics untouched, bit for bit
    assert np.allclose(seen.mean(axis=0), [0.004, -0.003, 0.05, 0.003, 0.002],
                       atol=[0.001, 0.001, math.radians(1.5), 0.001, 0.001])


# ------------------------------------------------------------------ the node

def settle(executor, sim, bridge):
    """Stop the sim and let the bridge receive what is still in flight: then counts can be compared."""
    executor.remove_node(sim)
    for _ in range(20):
        executor.spin_once(timeout_sec=0.01)


def frame_ns(bridge):
    return [convert.ns_from_stamp(m.header.stamp) for m in bridge.frames]


def truth_ns(bridge):
    return [convert.ns_from_stamp(m.header.stamp) for m in bridge.truth]


def test_preset_realistic_declares_the_values_in_effect(executor, spin, ros_context):
    sim, _ = run_sim(executor, spin, ros_context, until=0.1, preset="realistic", radio_drop=0.2)
    for name, value in dict(REALISTIC, radio_drop=0.2).items():   # set on purpose: wins over the preset
        assert sim.get_parameter(name).value == value, name
        assert getattr(sim.p, name) == value
    d = sim.describe_parameters(["camera_noise_xy", "camera_drop", "preset"])
    assert d[0].type == ParameterType.PARAMETER_DOUBLE and d[0].read_only
    assert (d[0].floating_point_range[0].from_value, d[0].floating_point_range[0].to_value) == (0.0, 0.05)
    assert d[1].floating_point_range[0].to_value == 0.9
    assert "realistic" in d[2].additional_constraints
    assert sim.command_delay_ns == round((0.015 + 0.035) * NS)


def test_bad_preset_is_refused(ros_context):
    with pytest.raises(ValueError, match="preset"):
        SimNode(context=ros_context, parameter_overrides=sim_params(preset="chaos"))


def test_noise_and_missing_ball_through_the_pixels(executor, spin, ros_context):
    """Each frame shows the robots and the ball displaced by exactly the noise drawn for it.

    The draws are re-made from the seed (frame k's faults depend only on the
    seed and k) and compared with what the vision's detector finds in the
    published pixels against the truth.
    """
    sim, bridge = run_sim(executor, spin, ros_context, until=3.0, preset="realistic", ball_missing=0.2,
                          command=lambda t: {i: (-0.1, 0.1) for i in range(5)})  # turn in place
    settle(executor, sim, bridge)
    rng = np.random.default_rng([sim.p.seed, 1])
    drawn = [faults.draw_frame(rng, 10, sim.camera_faults) for _ in range(len(bridge.truth))]
    truth = {convert.ns_from_stamp(m.header.stamp): m for m in bridge.truth}
    cam = convert.model_from_camera_info(bridge.infos[-1])
    err, off, ball_err, ball_off, missing = [], [], [], [], 0
    for m in bridge.frames:
        ns = convert.ns_from_stamp(m.header.stamp)
        f = drawn[round(ns * 30 / NS)]
        d = detect(convert.rgb_from_image(m), cam)
        real = convert.poses_from_array(truth[ns])
        for i in range(5):
            err.append(np.subtract(d.ours[i].as_tuple(), real[i].as_tuple()))
            off.append(f.robot_offsets[i])
        assert (d.ball is None) == f.ball_hidden
        missing += d.ball is None
        if d.ball is not None:
            ball_err.append(d.ball)
            ball_off.append(f.ball_offset)
    err, off = np.array(err), np.array(off)
    err[:, 2] = np.remainder(err[:, 2] + np.pi, 2 * np.pi) - np.pi
    assert 0.0012 < off[:, :2].std() < 0.0018                         # 1.5 mm asked, ~450 samples
    resid = err[:, :2] - off[:, :2]
    assert np.sqrt(np.mean(resid ** 2)) < 0.0006, np.sqrt(np.mean(resid ** 2))   # the vision's own error
    # Heading: the detector's own heading error (0.6 deg RMSE, README) is of the
    # size of the noise; the detected turn still follows the drawn one.
    assert np.corrcoef(err[:, 2], off[:, 2])[0, 1] > 0.45, np.corrcoef(err[:, 2], off[:, 2])[0, 1]
    slope = np.polyfit(off[:, 2], err[:, 2], 1)[0]
    assert 0.7 < slope < 1.3, slope
    assert missing == sim.stats["ball_hidden"]
    assert 0.1 * len(bridge.frames) < missing < 0.3 * len(bridge.frames)   # 20 % asked, 90 frames
    ball_resid = np.array(ball_err) - np.array(ball_off)
    assert np.sqrt(np.mean(ball_resid ** 2)) < 0.0012       # the ball stands at the centre (kickoff)
    assert sim.stats["lockstep_timeouts"] == 0


def test_dropped_frames_are_not_published_and_lockstep_goes_on(executor, spin, ros_context):
    sim, bridge = run_sim(executor, spin, ros_context, until=3.0, camera_drop=0.3,
                          command=lambda t: {0: (0.3, 0.3)})
    settle(executor, sim, bridge)
    frames, truth = frame_ns(bridge), truth_ns(bridge)
    step = NS // 30
    assert truth == [k * NS // 30 for k in range(len(truth))]      # truth and /clock at every frame
    dropped = sorted(set(truth) - set(frames))
    assert set(frames) <= set(truth)
    assert sim.stats["camera_dropped"] == len(dropped) and sim.stats["camera_frames"] == len(frames)
    assert 0.15 < len(dropped) / len(truth) < 0.45                   # 30 % asked, ~100 frames
    assert max(np.diff(frames)) >= 2 * step - 1                      # real gaps
    assert {convert.ns_from_stamp(m.header.stamp) for m in bridge.infos} == set(frames)  # no info either
    # Nobody answered the dropped frames, and lockstep never waited for them.
    assert sim.stats["lockstep_timeouts"] == 0
    assert len(frames) - 1 <= sim.stats["radio_packets"] <= len(frames)  # the last answer may be in flight


@pytest.mark.parametrize("delay", [0.0, 0.035])
def test_camera_delay_holds_every_command_back(executor, spin, ros_context, delay):
    """The command answering the frame of t = 1 s drives the wheels from 1 s + radio_latency + delay."""
    go = round(1.0 * NS)
    cmd = lambda t: {0: (0.5, 0.5)} if round(t * NS) >= go else None   # ACK_ONLY before
    sim, bridge = run_sim(executor, spin, ros_context, until=1.3, command=cmd, camera_delay=delay)
    assert sim.command_delay_ns == round((0.015 + delay) * NS)
    truth = {convert.ns_from_stamp(m.header.stamp): convert.pose2d(m.poses[0]) for m in bridge.truth}
    start = truth[go]
    moved = {ns: math.hypot(p.x - start.x, p.y - start.y) for ns, p in truth.items() if ns > go}
    first = min(ns for ns, d in moved.items() if d > 1e-5)
    # Wheels start at the first physics step at or after 1 s + delay (steps of 1/240 s);
    # the first frame after that shows the motion.
    starts = math.ceil((1.0 + 0.015 + delay) * 240 - 1e-6) / 240
    assert first == min(ns for ns in truth if ns > round(starts * NS)), (first, starts)
    assert all(d < 1e-5 for ns, d in moved.items() if ns < first)


def run_hashes(executor, spin, ctx, seed, precompute=True, **params):
    cmd = lambda t: {i: (0.5 * math.sin(t * (i + 1)), 0.5 * math.cos(t * (i + 2))) for i in range(5)}
    params = dict(dict(seed=seed, opponent="mix", preset="realistic", camera_drop=0.1), **params)
    if not precompute:  # everything after the answer, as lockstep did before it computed ahead
        real = SimNode._precompute
        SimNode._precompute = lambda self: None
    try:
        sim, bridge = run_sim(executor, spin, ctx, until=2.0, command=cmd, **params)
    finally:
        if not precompute:
            SimNode._precompute = real
    images = [(convert.ns_from_stamp(m.header.stamp), hashlib.sha1(bytes(m.data)).hexdigest())
              for m in bridge.frames if m.header.stamp.sec < 2]
    truth = [(convert.ns_from_stamp(m.header.stamp), [(p.position.x, p.position.y) for p in m.poses])
             for m in bridge.truth if m.header.stamp.sec < 2]
    for n in (sim, bridge):
        executor.remove_node(n)
        n.destroy_node()
    return images, truth


@pytest.mark.parametrize("preset", ["ideal", "realistic"])
def test_lockstep_computing_ahead_while_waiting_changes_nothing(executor, spin, ros_context, preset):
    """While a frame waits for its answer, lockstep computes the physics the answer cannot change
    (ideal: 4 of 8 steps, a 15 ms delay; realistic: 50 ms, the whole next frame and its image):
    the same images and truth as computing it all after the answer."""
    assert run_hashes(executor, spin, ros_context, 5, preset=preset) == \
        run_hashes(executor, spin, ros_context, 5, precompute=False, preset=preset)


def test_realistic_lockstep_runs_are_reproducible_by_seed(executor, spin, ros_context):
    a, b, c = (run_hashes(executor, spin, ros_context, seed) for seed in (5, 5, 6))
    assert len(a[1]) == 60 and 40 < len(a[0]) < 60
    assert a == b
    assert a[0] != c[0] and a[1] != c[1]
