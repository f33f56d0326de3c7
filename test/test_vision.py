"""Tests of cmsoccer_control.vision on frames rendered by the simulator (no ROS).

One World per module (creation ~0.1 s, a frame ~5-10 ms). Robots not in a
test are parked far off the field, where the camera does not see them.
"""
from __future__ import annotations

import itertools
import math
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from cmsoccer_control.vision import (Detections, Tracker, VisionParams, _components, _fit_markers, detect,
                                     find_blobs, refine_ours)
from cmsoccer_msgs_py.field import (BALL_RADIUS, HALF_LENGTH, HALF_WIDTH, ROBOT_RADIUS,
                                    ROBOTS_PER_TEAM, wrap_angle)
from cmsoccer_msgs_py.types import Pose2D
from cmsoccer_sim.world import World, WorldParams

ROOT = Path(__file__).resolve().parents[1]
FRAME_DT = 1.0 / 30.0
POS_TOL = 0.005               # m
HEADING_TOL = math.radians(3.0)


# --- fixtures and helpers -----------------------------------------------------------------------

@pytest.fixture(scope="module")
def world():
    w = World()
    yield w
    w.close()


@pytest.fixture(scope="module")
def camera(world):
    return world.camera


def park_all(world: World) -> None:
    for team in ("yellow", "blue"):
        for i in range(ROBOTS_PER_TEAM):
            park(world, team, i)
    world.place_ball(20.0, 20.0)


def park(world: World, team: str, i: int) -> None:
    world.place_robot(team, i, 10.0 + i, 10.0 if team == "yellow" else 12.0, 0.0)


def random_scene(rng, n_robots=10, margin=0.08):
    """Non-overlapping robot centres (>= 13 cm apart) and a free ball position."""
    pts = []
    while len(pts) < n_robots:
        x = rng.uniform(-HALF_LENGTH + margin, HALF_LENGTH - margin)
        y = rng.uniform(-HALF_WIDTH + margin, HALF_WIDTH - margin)
        if all(math.hypot(x - a, y - b) >= 2 * ROBOT_RADIUS + 0.01 for a, b in pts):
            pts.append((x, y))
    while True:
        bx = rng.uniform(-HALF_LENGTH + 0.05, HALF_LENGTH - 0.05)
        by = rng.uniform(-HALF_WIDTH + 0.05, HALF_WIDTH - 0.05)
        if all(math.hypot(bx - a, by - b) >= ROBOT_RADIUS + BALL_RADIUS + 0.01 for a, b in pts):
            return pts, (bx, by)


def place_scene(world, rng):
    """Five of ours (yellow), five opponents, the ball; returns the truth."""
    pts, ball = random_scene(rng)
    ours = {}
    for i in range(ROBOTS_PER_TEAM):
        phi = rng.uniform(-math.pi, math.pi)
        world.place_robot("yellow", i, pts[i][0], pts[i][1], phi)
        ours[i] = (pts[i][0], pts[i][1], phi)
        world.place_robot("blue", i, pts[5 + i][0], pts[5 + i][1], rng.uniform(-math.pi, math.pi))
    world.place_ball(*ball)
    return ours, pts[5:], ball


def match_points(truth, found):
    """Distances of the best one-to-one matching (brute force, n <= 5)."""
    truth, found = np.asarray(truth, float), np.asarray(found, float)
    assert len(found) == len(truth)
    best = None
    for perm in itertools.permutations(range(len(found))):
        d = np.linalg.norm(truth - found[list(perm)], axis=1)
        if best is None or d.sum() < best.sum():
            best = d
    return best


def pose_errors(det: Detections, ours: dict):
    pos, head = [], []
    for i, (x, y, phi) in ours.items():
        assert i in det.ours, f"robot {i} not found"
        q = det.ours[i]
        pos.append(math.hypot(q.x - x, q.y - y))
        head.append(abs(wrap_angle(q.phi - phi)))
    return np.array(pos), np.array(head)


def rms(a):
    return float(np.sqrt(np.mean(np.square(a))))


# --- parameters ---------------------------------------------------------------------------------

def test_config_yaml_equals_defaults():
    doc = yaml.safe_load((ROOT / "config" / "vision_tracker.yaml").read_text())
    ros = dict(doc["/**/vision_tracker"]["ros__parameters"])
    assert ros.pop("team") in ("yellow", "blue")
    ros.pop("use_sim_time", None)
    assert VisionParams.from_dict(ros) == VisionParams()
    # Every parameter is in the file (no silent defaults), each of a ROS type.
    assert set(ros) == set(VisionParams().to_dict())
    for key, value in ros.items():
        ok = isinstance(value, (bool, int, float, str)) or (
            isinstance(value, list) and len({type(v) for v in value}) == 1)
        assert ok, key


def test_from_dict_round_trip_and_errors():
    p = VisionParams(ball_max_dist=33.0, dot_min_area=20, yellow_rgb=(250, 220, 10))
    assert VisionParams.from_dict(p.to_dict()) == p
    assert VisionParams.from_dict({"max_coast": 1}) == VisionParams(max_coast=1.0)  # int for a float
    with pytest.raises(ValueError, match="bogus.*typo_key|typo_key.*bogus"):
        VisionParams.from_dict({"bogus": 1, "typo_key": 2, "max_coast": 0.1})
    with pytest.raises(ValueError, match="dot_min_area"):
        VisionParams.from_dict({"dot_min_area": 1.5})
    with pytest.raises(ValueError, match="fit_markers"):
        VisionParams.from_dict({"fit_markers": 1})
    with pytest.raises(ValueError, match="ball_rgb"):
        VisionParams.from_dict({"ball_rgb": [255, 120]})
    with pytest.raises(ValueError, match="dot_min_area"):
        VisionParams(dot_min_area=200)


# --- segmentation -------------------------------------------------------------------------------

def test_components_match_scipy_label():
    """The sparse class-aware union-find equals scipy's labelling, per class."""
    from scipy import ndimage
    rng = np.random.default_rng(5)
    h, w = 40, 60
    for _ in range(20):
        img = rng.integers(0, 4, size=(h, w))  # 0 background, classes 1..3
        img[rng.random((h, w)) < 0.5] = 0
        idx = np.flatnonzero(img)
        cls = img.ravel()[idx]
        lab = _components(idx, cls, w)
        for c in (1, 2, 3):
            ref, n = ndimage.label(img == c, structure=np.ones((3, 3)))
            sel = cls == c
            mine = lab[sel]
            theirs = ref.ravel()[idx[sel]]
            # Same partition: a bijection between the two label sets.
            pairs = set(zip(mine.tolist(), theirs.tolist()))
            assert len(pairs) == len(set(mine.tolist())) == len(set(theirs.tolist())) == n


def test_rendered_colours_are_classified(world, camera):
    """Calibration check: every saturated pixel of a full scene gets a class,
    and the blobs are one per marker."""
    rng = np.random.default_rng(2)
    place_scene(world, rng)
    blobs = find_blobs(world.render())
    assert blobs.n_candidates == blobs.n_classified > 0
    counts = np.bincount(blobs.cls, minlength=8)
    assert counts.tolist() == [5, 5, 1, 1, 1, 1, 1, 1]


# --- detection ----------------------------------------------------------------------------------

def test_random_placements(world, camera):
    rng = np.random.default_rng(0)
    pos, head, opp, ball = [], [], [], []
    for _ in range(20):
        ours, theirs, ball_xy = place_scene(world, rng)
        det = detect(world.render(), camera)
        assert sorted(det.ours) == list(range(ROBOTS_PER_TEAM))
        e_pos, e_head = pose_errors(det, ours)
        pos.extend(e_pos)
        head.extend(e_head)
        assert len(det.opponents) == ROBOTS_PER_TEAM
        opp.extend(match_points(theirs, det.opponents))
        assert det.ball is not None
        ball.append(math.hypot(det.ball[0] - ball_xy[0], det.ball[1] - ball_xy[1]))
        assert det.counts["unpaired_dots"] == 0 and det.counts["duplicate_ids"] == 0
    pos, head, opp, ball = map(np.array, (pos, head, opp, ball))
    print(f"\nours: position RMSE {rms(pos) * 1e3:.2f} mm, max {pos.max() * 1e3:.2f} mm; "
          f"heading RMSE {math.degrees(rms(head)):.2f} deg, max {math.degrees(head.max()):.2f} deg")
    print(f"opponents: RMSE {rms(opp) * 1e3:.2f} mm, max {opp.max() * 1e3:.2f} mm; "
          f"ball: RMSE {rms(ball) * 1e3:.2f} mm, max {ball.max() * 1e3:.2f} mm")
    assert pos.max() <= POS_TOL
    assert head.max() <= HEADING_TOL
    assert opp.max() <= POS_TOL
    assert ball.max() <= POS_TOL


def test_other_modes(world, camera):
    """Centroid-only headings (no marker fit) and colour-weighted centroids
    still find everything; the fit is what brings the heading under 3 deg."""
    rng = np.random.default_rng(10)
    scenes = []
    for _ in range(5):
        ours, _, _ = place_scene(world, rng)
        scenes.append((world.render(), ours))
    for params, head_rms in ((VisionParams(fit_markers=False), 2.0),
                             (VisionParams(colour_weighted_centroids=True), 1.0)):
        pos, head = [], []
        for img, ours in scenes:
            det = detect(img, camera, params)
            e_pos, e_head = pose_errors(det, ours)
            pos.extend(e_pos)
            head.extend(e_head)
        assert max(pos) <= POS_TOL
        assert math.degrees(rms(head)) <= head_rms


def test_duplicate_id_keeps_one(world, camera):
    """A second copy of robot 0's markers (pasted into an empty part of the
    frame) does not make two robot 0s; the duplicate is counted."""
    park_all(world)
    world.place_robot("yellow", 0, -0.5, 0.2, 0.3)
    img = world.render()
    u, v = camera.project([[-0.5, 0.2, 0.1]])[0].round().astype(int)
    patch = img[v - 12:v + 13, u - 12:u + 13].copy()
    u2, v2 = camera.project([[0.6, -0.3, 0.1]])[0].round().astype(int)
    img[v2 - 12:v2 + 13, u2 - 12:u2 + 13] = patch
    det = detect(img, camera)
    assert list(det.ours) == [0] and det.counts["duplicate_ids"] == 1
    assert det.counts["our_dots"] == 2 and det.counts["bars"] == 2


def test_marker_fits_of_a_frame_together_equal_each_alone(world, camera):
    """The fit stacks all robots' pixels into one array: each robot's result is exactly the one it
    gets when fitted alone, whatever the other robots' windows and pixel counts."""
    rng = np.random.default_rng(9)
    params = VisionParams()
    for _ in range(6):
        place_scene(world, rng)
        early = detect(world.render(), camera, refine=False)
        fits = [(fit, early.ours[rid]) for rid, fit in early.pending.items()]
        assert len(fits) == ROBOTS_PER_TEAM
        together = _fit_markers(fits[0][0].plane, params, fits)
        alone = [_fit_markers(fit.plane, params, [(fit, start)])[0] for fit, start in fits]
        # equal up to rounding (the plane mapping is one matrix product over all windows at once)
        assert np.allclose(together, alone, rtol=0.0, atol=1e-12)
    assert _fit_markers(fits[0][0].plane, params, []) == []


def test_refine_later_equals_detect(world, camera):
    """detect(refine=False) then refine_ours gives detect()'s poses exactly, the opponents and the
    ball already before the fit; the tracker's two halves give update()'s state."""
    rng = np.random.default_rng(4)
    whole, split = Tracker(), Tracker()
    for k in range(8):
        place_scene(world, rng)
        img = world.render()
        full = detect(img, camera)
        early = detect(img, camera, refine=False)
        assert not full.pending and sorted(early.pending) == sorted(early.ours) == list(range(ROBOTS_PER_TEAM))
        assert early.opponents == full.opponents and early.ball == full.ball and early.counts == full.counts
        late = refine_ours(early, VisionParams())
        assert late.ours == full.ours and not late.pending
        assert any(early.ours[i] != full.ours[i] for i in full.ours)  # the fit did move the start poses
        t = 0.1 * k
        state = whole.update(full, t)
        opps, opp_age = split.update_opponents(early, t)
        ours, ages = split.update_ours(late, t)
        assert (opps, opp_age, ours, ages) == (state.opponents, state.opponents_age, state.ours, state.ours_age)
    # without the fit nothing is pending: detect(refine=False) is the whole of fit_markers=False
    off = VisionParams(fit_markers=False)
    assert detect(img, camera, off, refine=False) == detect(img, camera, off)


def test_detect_time(world, camera):
    rng = np.random.default_rng(1)
    frames = []
    for _ in range(10):
        place_scene(world, rng)
        frames.append(world.render())
    detect(frames[0], camera)  # warm-up
    times = []
    for k in range(50):
        t0 = time.perf_counter()
        detect(frames[k % len(frames)], camera)
        times.append(time.perf_counter() - t0)
    times = np.array(times) * 1e3
    print(f"\ndetect(): {times.mean():.2f} ms per 480x270 frame (median {np.median(times):.2f}, "
          f"max {times.max():.2f}) over 50 frames")


def test_empty_field(world, camera):
    park_all(world)
    det = detect(world.render(), camera)
    assert det.ours == {} and det.opponents == [] and det.ball is None and det.unpaired == []
    assert det.counts["candidates"] == 0


def test_no_ball(world, camera):
    rng = np.random.default_rng(3)
    place_scene(world, rng)
    world.place_ball(20.0, 20.0)
    det = detect(world.render(), camera)
    assert det.ball is None
    assert len(det.ours) == ROBOTS_PER_TEAM and len(det.opponents) == ROBOTS_PER_TEAM


def test_ball_touching_a_robot(world, camera):
    """The ball against a robot's front (beside its bar) is still found and
    the robot keeps its id."""
    park_all(world)
    for k, phi in enumerate(np.linspace(-math.pi, math.pi, 8, endpoint=False)):
        x, y = -0.6 + 0.4 * (k % 4), 0.3 - 0.6 * (k // 4)
        world.place_robot("yellow", 0, x, y, phi)
        d = ROBOT_RADIUS + BALL_RADIUS + 0.001
        bx, by = x + d * math.cos(phi), y + d * math.sin(phi)
        world.place_ball(bx, by)
        det = detect(world.render(), camera)
        assert det.ball is not None and math.hypot(det.ball[0] - bx, det.ball[1] - by) <= POS_TOL
        assert list(det.ours) == [0]
        assert math.hypot(det.ours[0].x - x, det.ours[0].y - y) <= POS_TOL
        assert abs(wrap_angle(det.ours[0].phi - phi)) <= HEADING_TOL


def test_missing_robots(world, camera):
    rng = np.random.default_rng(4)
    ours, _, _ = place_scene(world, rng)
    tracker = Tracker(VisionParams())
    t = 0.0
    st = tracker.update(detect(world.render(), camera), t)
    assert all(st.ours[i].valid for i in range(ROBOTS_PER_TEAM))
    park(world, "yellow", 1)
    park(world, "yellow", 3)
    det = detect(world.render(), camera)
    assert sorted(det.ours) == [0, 2, 4]            # absent, not guessed
    assert len(det.opponents) == ROBOTS_PER_TEAM
    max_coast = tracker.params.max_coast
    for k in range(1, 10):
        t = k * FRAME_DT
        st = tracker.update(det, t)
        for i in (0, 2, 4):
            assert st.ours[i] == det.ours[i] and st.ours_age[i] == 0.0
        for i in (1, 3):
            if t <= max_coast:
                assert st.ours[i].valid                      # coasting on the last pose
                assert math.hypot(st.ours[i].x - ours[i][0], st.ours[i].y - ours[i][1]) <= POS_TOL
            else:
                assert not st.ours[i].valid and all(math.isnan(v) for v in st.ours[i].as_tuple())
    # A tracker that never saw them never reports them.
    st = Tracker().update(det, 0.0)
    assert not st.ours[1].valid and not st.ours[3].valid and st.ours_age[1] == math.inf


def test_tracker_keeps_identity_through_occlusion(world, camera):
    rng = np.random.default_rng(6)
    place_scene(world, rng)
    det = detect(world.render(), camera)
    tracker = Tracker()
    st0 = tracker.update(det, 0.0)
    hidden = 2
    held = st0.ours[hidden]
    occluded = Detections(ours={i: p for i, p in det.ours.items() if i != hidden},
                          opponents=list(det.opponents), ball=det.ball)
    for k in (1, 2, 3):                                 # 3 frames at 30 Hz = 0.1 s < max_coast
        st = tracker.update(occluded, k * FRAME_DT)
        assert st.ours[hidden] == held and st.ours_age[hidden] == pytest.approx(k * FRAME_DT)
        assert st.opponents == st0.opponents
    moved = dict(det.ours)
    moved[hidden] = Pose2D(held.x + 0.02, held.y, held.phi)  # back, having moved 2 cm
    st = tracker.update(Detections(ours=moved, opponents=list(det.opponents), ball=det.ball), 4 * FRAME_DT)
    assert st.ours[hidden] == moved[hidden] and st.ours_age[hidden] == 0.0
    assert {i: p for i, p in st.ours.items() if i != hidden} == {i: p for i, p in st0.ours.items() if i != hidden}


def test_opponent_slots_are_stable(world, camera):
    """Opponents keep their slot while they move and their detection order changes;
    one unseen beyond max_coast frees its slot, and a new one takes a free slot."""
    rng = np.random.default_rng(7)
    _, theirs, _ = place_scene(world, rng)
    tracker = Tracker()
    st = tracker.update(detect(world.render(), camera), 0.0)
    slot_of = {}
    for j, (x, y) in enumerate(theirs):
        d = [math.hypot(x - a, y - b) for a, b in st.opponents]
        slot_of[j] = int(np.argmin(d))
    assert sorted(slot_of.values()) == list(range(ROBOTS_PER_TEAM))
    pts = np.array(theirs)
    for k in range(1, 6):
        pts = pts + 0.03 * np.array([[1, 0], [0, 1], [-1, 0], [0, -1], [0.7, 0.7]])  # 0.9 m/s
        shuffled = [tuple(p) for p in pts[rng.permutation(len(pts))]]
        st = tracker.update(Detections(opponents=shuffled), k * FRAME_DT)
        for j in range(len(pts)):
            assert st.opponents[slot_of[j]] == pytest.approx(tuple(pts[j]))
    # Opponent 0 vanishes: its slot coasts, then empties.
    t = 5 * FRAME_DT
    others = [tuple(p) for p in pts[1:]]
    for k in range(1, 9):
        st = tracker.update(Detections(opponents=others), t + k * FRAME_DT)
        empty = math.isnan(st.opponents[slot_of[0]][0])
        assert empty == (k * FRAME_DT > tracker.params.max_coast + 1e-9)
    # A new dot far from every track takes the free slot.
    st = tracker.update(Detections(opponents=others + [(0.0, 0.0)]), t + 10 * FRAME_DT)
    assert st.opponents[slot_of[0]] == (0.0, 0.0)


def test_two_robots_touching(world, camera):
    """Two of ours 12 cm apart centre to centre (bodies touching), in several
    relative headings, including bars face to face; also ours against an opponent."""
    park_all(world)
    cases = [(0.0, math.pi), (math.pi / 2, math.pi / 2), (0.0, 0.0), (math.pi, 0.0),
             (math.pi / 4, -3 * math.pi / 4), (1.0, 2.5), (-2.0, 0.3)]
    for k, (phi_a, phi_b) in enumerate(cases):
        x0, y0 = -0.9 + 0.3 * k, 0.2 * ((k % 3) - 1)
        ang = 0.4 * k
        xa, ya = x0, y0
        xb, yb = x0 + 0.12 * math.cos(ang), y0 + 0.12 * math.sin(ang)
        # Orient the headings relative to the line between the robots.
        world.place_robot("yellow", 0, xa, ya, ang + phi_a)
        world.place_robot("yellow", 3, xb, yb, ang + phi_b)
        world.place_robot("blue", 0, xa - 0.12 * math.sin(ang), ya + 0.12 * math.cos(ang), 0.0)
        det = detect(world.render(), camera)
        assert sorted(det.ours) == [0, 3], (k, det.counts)
        e_pos, e_head = pose_errors(det, {0: (xa, ya, ang + phi_a), 3: (xb, yb, ang + phi_b)})
        assert e_pos.max() <= POS_TOL and e_head.max() <= HEADING_TOL, (k, e_pos, np.degrees(e_head))
        assert len(det.opponents) == 1
        assert match_points([(xa - 0.12 * math.sin(ang), ya + 0.12 * math.cos(ang))], det.opponents)[0] <= POS_TOL


def test_blue_as_our_team():
    """our_team='blue' with blue patterned: ours are the blue robots, yellow dots opponents."""
    w = World(WorldParams(patterned_teams=("blue",)))
    try:
        cam = w.camera
        rng = np.random.default_rng(8)
        pts, ball = random_scene(rng)
        truth = {}
        for i in range(ROBOTS_PER_TEAM):
            phi = rng.uniform(-math.pi, math.pi)
            w.place_robot("blue", i, *pts[i], phi)
            truth[i] = (*pts[i], phi)
            w.place_robot("yellow", i, *pts[5 + i], 0.0)
        w.place_ball(*ball)
        det = detect(w.render(), cam, our_team="blue")
        e_pos, e_head = pose_errors(det, truth)
        assert e_pos.max() <= POS_TOL and e_head.max() <= HEADING_TOL
        assert match_points(pts[5:], det.opponents).max() <= POS_TOL
        # Read as yellow, the same frame has no robot of ours (yellow has no bars).
        det_y = detect(w.render(), cam, our_team="yellow")
        assert det_y.ours == {} and len(det_y.unpaired) == 5 and len(det_y.opponents) == 5
    finally:
        w.close()


def test_world_camera_matches_rendered_pixels(world):
    park_all(world)
    rng = np.random.default_rng(9)
    err = []
    for _ in range(10):
        x, y = rng.uniform(-1.2, 1.2), rng.uniform(-0.6, 0.6)
        world.place_ball(x, y)
        b = detect(world.render(), world.camera).ball
        err.append((b[0] - x, b[1] - y))
    bias = np.linalg.norm(np.mean(err, axis=0))
    assert bias < 0.001, f"ball position bias {bias * 1e3:.1f} mm with world.camera"


def test_tracker_follows_opponents_that_all_jump_at_once():
    """After a kickoff reset every opponent is beyond the gate: fresh detections replace coasted tracks."""
    from cmsoccer_control.vision import Detections, Tracker
    tr = Tracker()
    before = [(0.1 * i, 0.5) for i in range(5)]
    after = [(0.1 * i + 1.0, -0.5) for i in range(5)]
    tr.update(Detections(opponents=before), 0.0)
    state = tr.update(Detections(opponents=after), 1 / 30)
    got = sorted(p for p in state.opponents if np.isfinite(p[0]))
    assert got == sorted(after)
