"""The vision core of CMUnited-98 (paper section 2): colour blobs -> poses.

Pure numpy, no ROS. One overhead camera frame (RGB, uint8) and its
`CameraModel` give our five robots (position and orientation, identified by
the colour of their id bar), the positions of the five opponents and the
position of the ball. The marker contract is `cmsoccer_sim.markers`: a
team-colour dot at every robot's centre; our robots also carry an id-coloured
bar BAR_OFFSET ahead of the centre, its long axis perpendicular to the
heading; the ball is orange; floor white, walls grey, robot tops black.

Pipeline of `detect` (a 480x270 frame with five robots of ours: ~2.5 ms on
the 2-core machine of 15 Dec; 3.1 ms on the 2.3x slower one of 17 Dec, of
which ~1.6 ms is the marker fit of step 6, all five robots at once).
`detect(refine=False)` stops before step 6 and `refine_ours` runs it, so that
the vision node can publish the opponents and the ball first:

1. Prefilter: a pixel is a marker candidate if its saturation
   max(r,g,b) - min(r,g,b) >= `min_saturation`. White floor, grey walls and
   goals and black robot tops have saturation ~0, so only a few hundred pixels
   of a frame survive; everything below works on that sparse set only.
2. Colour classes: the candidate's colour is brightness-normalised (scaled so
   that its largest channel is 255; the renderer's lighting is a scalar factor
   per surface, so this recovers the material colour, e.g. rendered yellow
   (169, 153, 0) -> (255, 230, 0)) and compared with each class's reference
   colour; the nearest class wins if it is within that class's `*_max_dist`
   (Euclidean, 0..255 units), otherwise the pixel is dropped.
3. Blobs: 8-connected components of same-class pixels (class-aware union-find
   on the sparse pixel set, so touching blobs of different colours -- the dot
   and bar of one robot, a bar and the ball -- stay apart). Per blob: area,
   centroid (sub-pixel; optionally weighted by colour closeness) and second
   moments (for the bar's principal axis and the ball's roundness).
4. Field plane: centroids go through the camera's plane homography (as
   `camera.pixels_to_plane`, inverted once per frame) at the height of
   the marker: robot markers at `robot_marker_height` (ROBOT_HEIGHT), the ball
   centre at `ball_height` (BALL_RADIUS), so perspective parallax is removed.
5. Our robots: each of our team's dots is paired with the nearest id bar at a
   distance in [bar_min_dist, bar_max_dist] (greedy, globally nearest pairs
   first; a dot and a bar are used once). Id = the bar's colour; heading =
   direction dot -> bar, blended with the normal of the bar's principal axis
   (`heading_axis_weight`). Opponents: the other team's dots. Ball: the
   largest orange blob that is round enough.
6. Marker fit (`fit_markers`): at 6.7 mm per pixel the bar is 12 x 2.7 px
   and its centroid only 5 px from the dot's, so centroids alone give ~1.1 deg
   RMS heading error (3.6 deg worst). The fit matches the whole marker
   outline (dot and bar model) to the two pixel masks and takes the posterior
   mean pose: ~0.7 deg RMS, and ~0.4 mm position RMS (see `_fit_markers`).
   Even with a perfect model this stays information-limited: about 1 robot
   pose in 200 is still off by more than 3 deg at this resolution.

`Tracker` keeps identities across frames (coasting of unseen robots for up to
`max_coast` seconds, stable opponent slots by gated nearest neighbour).
"""
from __future__ import annotations

import array
import functools
import math
from dataclasses import dataclass, field as dc_field, fields, replace
from typing import Mapping, Optional

import numpy as np

from cmsoccer_msgs_py.field import BALL_RADIUS, ROBOT_HEIGHT, ROBOT_RADIUS, ROBOTS_PER_TEAM, TEAMS
from cmsoccer_msgs_py.types import NAN, UNSEEN, CameraModel, Pose2D

__all__ = [
    "CLASS_NAMES",
    "VisionParams",
    "Blobs",
    "Detections",
    "classify_pixels",
    "find_blobs",
    "detect",
    "refine_ours",
    "TrackState",
    "Tracker",
]

# Colour classes, in the order of the class indices used below.
CLASS_NAMES = ("yellow", "blue", "ball", "id0", "id1", "id2", "id3", "id4")
_YELLOW, _BLUE, _BALL, _ID0 = 0, 1, 2, 3
_TEAM_CLASS = {"yellow": _YELLOW, "blue": _BLUE}

RGB = tuple  # (r, g, b), ints 0..255


@dataclass(frozen=True)
class VisionParams:
    """Thresholds of the vision core and the tracker.

    Colours are *reference colours after brightness normalisation* (the pixel
    scaled so its largest channel is 255); for the simulator these equal the
    material colours of `cmsoccer_sim.markers`. `*_max_dist` is the largest
    Euclidean distance (0..255 units) from the reference at which a pixel
    still belongs to the class. Calibrated on 40 rendered frames: every
    candidate pixel is within 1.5 of its class's reference (team colours,
    ball), 15 (red) or 21 (cyan: the bar's lit sides); the closest two
    references (ball / red id0) are 103 apart, so 40 leaves margin both ways.
    Areas are in pixels of the 480x270 image at 4 m (the rendered ranges are
    noted beside them). The saturation of every marker pixel is >= 105, that
    of floor, walls, goals and robot tops 0.

    Marker geometry (for the fit) follows `cmsoccer_sim.markers`, except
    `dot_radius`: the renderer draws the team dot ~0.8 mm larger than its
    25 mm (area 47 px, not 44), and the fit uses that effective radius.
    """

    # 1. prefilter
    min_saturation: int = 60              # max(r,g,b) - min(r,g,b), 0..255
    # 2. colour classes: reference colour and max distance
    yellow_rgb: RGB = (255, 230, 0)
    yellow_max_dist: float = 40.0
    blue_rgb: RGB = (0, 110, 255)
    blue_max_dist: float = 40.0
    ball_rgb: RGB = (255, 120, 0)
    ball_max_dist: float = 40.0
    id0_rgb: RGB = (240, 20, 20)          # red
    id0_max_dist: float = 40.0
    id1_rgb: RGB = (255, 40, 255)         # magenta
    id1_max_dist: float = 40.0
    id2_rgb: RGB = (0, 240, 240)          # cyan
    id2_max_dist: float = 40.0
    id3_rgb: RGB = (150, 255, 80)         # lime
    id3_max_dist: float = 40.0
    id4_rgb: RGB = (150, 40, 255)         # violet
    id4_max_dist: float = 40.0
    # 3. blob areas (pixels)
    dot_min_area: int = 15                # rendered: 44..52
    dot_max_area: int = 100
    bar_min_area: int = 10                # rendered: 29..37
    bar_max_area: int = 80
    ball_min_area: int = 6                # rendered: 27..31 (small minimum: a ball half hidden by a robot)
    ball_max_area: int = 80
    ball_max_elongation: float = 2.0      # sqrt(major / minor second moment); a disc is 1, rendered <= 1.15
    colour_weighted_centroids: bool = False  # weight pixels by 1 - dist/max_dist (see find_blobs)
    # 4. heights of the marker planes (m)
    robot_marker_height: float = ROBOT_HEIGHT
    ball_height: float = BALL_RADIUS
    # 5./6. marker geometry (m) and the marker fit
    bar_offset: float = 0.035             # nominal dot -> bar distance (markers.BAR_OFFSET)
    dot_radius: float = 0.0258            # effective rendered radius (markers.TEAM_DOT_RADIUS = 0.025, see below)
    bar_length: float = 0.080             # across the heading (markers.BAR_LENGTH)
    bar_width: float = 0.018              # along the heading (markers.BAR_WIDTH)
    fit_markers: bool = True              # refine our poses by fitting the marker model to the pixels
    fit_phi_range: float = 4.0            # deg, +- around the centroid/axis heading
    fit_phi_step: float = 0.5             # deg (0.25 gave the same accuracy, 0.5 ms slower per frame)
    fit_shift_range: float = 0.00175      # m, +- around the dot centroid
    fit_shift_step: float = 0.00025       # m
    fit_beta: float = 3.0                 # posterior exp(-beta * mismatched pixels)
    fit_max_mismatch: float = 0.25        # reject a fit whose mismatched pixels exceed this x (dot + bar area)
    # 5. pairing of our dots with id bars (m), heading blend of the start
    bar_min_dist: float = 0.015           # nominal 0.035
    bar_max_dist: float = ROBOT_RADIUS    # a bar belongs to a dot within the robot radius
    heading_axis_weight: float = 0.5      # 0: dot->bar direction only, 1: bar axis normal only
    # Tracker
    max_coast: float = 0.2                # s, hold an unseen robot's last pose this long
    opponent_gate: float = 0.3            # m, max jump of an opponent track between frames

    def __post_init__(self):
        for name in CLASS_NAMES:
            rgb = getattr(self, f"{name}_rgb")
            if len(rgb) != 3 or any(not (0 <= int(c) <= 255) for c in rgb):
                raise ValueError(f"{name}_rgb must be 3 ints in 0..255, got {rgb!r}")
            if not getattr(self, f"{name}_max_dist") > 0.0:
                raise ValueError(f"{name}_max_dist must be > 0")
        for kind in ("dot", "bar", "ball"):
            lo, hi = getattr(self, f"{kind}_min_area"), getattr(self, f"{kind}_max_area")
            if not 1 <= lo <= hi:
                raise ValueError(f"need 1 <= {kind}_min_area <= {kind}_max_area, got {lo}, {hi}")
        if not 0 < self.min_saturation <= 255:
            raise ValueError("min_saturation must be in 1..255")
        if not 0.0 <= self.bar_min_dist < self.bar_max_dist:
            raise ValueError("need 0 <= bar_min_dist < bar_max_dist")
        if not 0.0 <= self.heading_axis_weight <= 1.0:
            raise ValueError("heading_axis_weight must be in [0, 1]")
        if self.ball_max_elongation < 1.0:
            raise ValueError("ball_max_elongation must be >= 1")
        if self.max_coast < 0.0 or self.opponent_gate <= 0.0:
            raise ValueError("need max_coast >= 0 and opponent_gate > 0")
        if not (self.fit_phi_range > 0 and self.fit_phi_step > 0 and self.fit_shift_range > 0
                and self.fit_shift_step > 0 and self.fit_beta > 0 and self.fit_max_mismatch >= 0):
            raise ValueError("fit_* ranges, steps and beta must be > 0 (fit_max_mismatch >= 0)")
        if not (self.dot_radius > 0 and self.bar_length > 0 and self.bar_width > 0 and self.bar_offset > 0):
            raise ValueError("marker geometry (dot_radius, bar_*) must be > 0")

    # --- (de)serialisation: the flat dict under ros__parameters ---------------------------------
    @classmethod
    def from_dict(cls, d: Mapping) -> "VisionParams":
        """From a flat dict of ROS parameter values (lists for colours).

        Unknown keys raise ValueError naming them; missing keys keep their
        defaults. Ints are accepted for float fields; bools are never numbers.
        """
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(set(d) - set(known))
        if unknown:
            raise ValueError(f"unknown vision parameter(s): {', '.join(unknown)}")
        defaults = cls()
        kw = {}
        for key, value in d.items():
            kw[key] = _coerce(key, value, getattr(defaults, key))
        return cls(**kw)

    def to_dict(self) -> dict:
        """Plain ROS parameter types: bool, int, float, str, list of int."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = [int(c) for c in v] if isinstance(v, tuple) else v
        return out

    # --- derived arrays (cached per instance) ---------------------------------------------------
    def _class_tables(self):
        tab = self.__dict__.get("_tables")
        if tab is None:
            refs = np.array([getattr(self, f"{n}_rgb") for n in CLASS_NAMES], dtype=np.float64)
            maxd = np.array([getattr(self, f"{n}_max_dist") for n in CLASS_NAMES], dtype=np.float64)
            tab = (refs, maxd)
            object.__setattr__(self, "_tables", tab)  # a cache, not a field: eq/hash unaffected
        return tab


def _coerce(key, value, default):
    bad = ValueError(f"vision parameter {key}: expected {type(default).__name__}, got {value!r}")
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise bad
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise bad
        return int(value)
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise bad
        return float(value)
    if isinstance(default, tuple):
        # rclpy hands integer arrays over as array.array('q').
        if not isinstance(value, (list, tuple, array.array, np.ndarray)) or len(value) != len(default) or any(
                isinstance(c, bool) or not isinstance(c, (int, np.integer)) for c in value):
            raise ValueError(f"vision parameter {key}: expected a list of {len(default)} ints, got {value!r}")
        return tuple(int(c) for c in value)
    raise bad


# ------------------------------------------------------------------------------------------------
# Segmentation
# ------------------------------------------------------------------------------------------------

def _candidates(rgb: np.ndarray, min_saturation: int) -> np.ndarray:
    """Flat indices (sorted) of the pixels with max - min channel >= min_saturation."""
    r, g, b = rgb[:, :, 0], rgb[:, :, 1], rgb[:, :, 2]
    mx = np.maximum(np.maximum(r, g), b)
    mn = np.minimum(np.minimum(r, g), b)
    mx -= mn  # uint8, no wrap since mx >= mn
    return np.flatnonzero(mx >= min_saturation)


def classify_pixels(pixels: np.ndarray, params: VisionParams) -> tuple[np.ndarray, np.ndarray]:
    """(N,3) RGB -> (class index or -1, distance to that class's reference).

    Brightness-normalised nearest reference colour, accepted within the
    class's max distance.
    """
    refs, maxd = params._class_tables()
    px = pixels.astype(np.float64)
    peak = px.max(axis=1, keepdims=True)
    px *= 255.0 / np.maximum(peak, 1.0)
    d2 = ((px[:, None, :] - refs[None, :, :]) ** 2).sum(axis=2)
    cls = d2.argmin(axis=1)
    dist = np.sqrt(d2[np.arange(len(px)), cls])
    cls = np.where(dist <= maxd[cls], cls, -1)
    return cls, dist


def _components(idx: np.ndarray, cls: np.ndarray, width: int) -> np.ndarray:
    """Labels of the 8-connected same-class components of a sparse pixel set.

    idx: sorted flat pixel indices (v * width + u); cls: their classes.
    Returns, for each pixel, the position (in idx) of its component's first
    pixel. Union-find in numpy: edges to the forward neighbours found by
    searchsorted, then hook roots (larger to smaller) and compress until no
    edge joins two different roots.
    """
    n = len(idx)
    lab = np.arange(n)
    if n < 2:
        return lab
    u = idx % width
    ei, ej = [], []
    for off, col_ok in ((1, u < width - 1), (width - 1, u > 0), (width, None), (width + 1, u < width - 1)):
        tgt = idx + off
        pos = np.searchsorted(idx, tgt)
        pos_c = np.minimum(pos, n - 1)
        ok = (idx[pos_c] == tgt) & (cls[pos_c] == cls)
        if col_ok is not None:
            ok &= col_ok
        src = np.flatnonzero(ok)
        ei.append(src)
        ej.append(pos_c[src])
    ei = np.concatenate(ei)
    ej = np.concatenate(ej)
    while len(ei):
        a, b = lab[ei], lab[ej]
        diff = a != b
        if not diff.any():
            break
        a, b = a[diff], b[diff]
        ei, ej = ei[diff], ej[diff]
        np.minimum.at(lab, np.maximum(a, b), np.minimum(a, b))
        while True:  # path compression: every label points at its root
            nxt = lab[lab]
            if np.array_equal(nxt, lab):
                break
            lab = nxt
    return lab


@dataclass
class Blobs:
    """Connected same-colour blobs of one frame (parallel arrays, pixel units)."""

    cls: np.ndarray      # class index (CLASS_NAMES)
    area: np.ndarray     # pixels
    u: np.ndarray        # centroid, sub-pixel
    v: np.ndarray
    cuu: np.ndarray      # second central moments (pixel^2)
    cuv: np.ndarray
    cvv: np.ndarray
    n_candidates: int = 0   # saturated pixels
    n_classified: int = 0   # of which got a colour class
    width: int = 0          # image width (to unravel pixel indices)
    pixels: np.ndarray = dc_field(default_factory=lambda: np.zeros(0, int))  # flat indices, grouped by blob
    start: np.ndarray = dc_field(default_factory=lambda: np.zeros(1, int))   # blob k: pixels[start[k]:start[k+1]]

    def pixels_of(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(u, v) integer pixel coordinates of blob k."""
        p = self.pixels[self.start[k]:self.start[k + 1]]
        return p % self.width, p // self.width

    def __len__(self):
        return len(self.cls)

    def elongation(self) -> np.ndarray:
        """sqrt(major / minor eigenvalue) of the second moments (1 for a disc)."""
        tr = self.cuu + self.cvv
        det = self.cuu * self.cvv - self.cuv ** 2
        disc = np.sqrt(np.maximum(tr * tr / 4 - det, 0.0))
        l1, l2 = tr / 2 + disc, np.maximum(tr / 2 - disc, 1e-9)
        return np.sqrt(l1 / l2)


def find_blobs(rgb: np.ndarray, params: VisionParams = VisionParams()) -> Blobs:
    """Steps 1-3 of the pipeline: candidates, colour classes, connected blobs."""
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] < 3 or rgb.dtype != np.uint8:
        raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got {rgb.shape} {rgb.dtype}")
    h, w = rgb.shape[:2]
    idx = _candidates(rgb, params.min_saturation)
    n_cand = len(idx)
    pixels = rgb.reshape(h * w, rgb.shape[2])[idx, :3]
    cls, dist = classify_pixels(pixels, params)
    keep = cls >= 0
    idx, cls, dist = idx[keep], cls[keep], dist[keep]
    empty = np.zeros(0)
    if len(idx) == 0:
        return Blobs(np.zeros(0, int), empty, empty, empty, empty, empty, empty, n_cand, 0, w)
    lab = _components(idx, cls, w)
    roots, inv = np.unique(lab, return_inverse=True)
    u = (idx % w).astype(np.float64)
    v = (idx // w).astype(np.float64)
    if params.colour_weighted_centroids:
        # A pixel that straddles the blob's edge mixes the marker colour with
        # its surround and sits further from the reference: weight it less.
        # (The simulator's renderer does not anti-alias, so there it changes
        # nothing; with a real camera it reduces edge quantisation noise.)
        _, maxd = params._class_tables()
        wt = np.clip(1.0 - dist / maxd[cls], 0.05, 1.0)
    else:
        wt = np.ones(len(idx))
    m = len(roots)
    area = np.bincount(inv, minlength=m).astype(np.float64)
    sw = np.bincount(inv, wt, m)
    su = np.bincount(inv, wt * u, m) / sw
    sv = np.bincount(inv, wt * v, m) / sw
    du, dv = u - su[inv], v - sv[inv]
    cuu = np.bincount(inv, wt * du * du, m) / sw
    cuv = np.bincount(inv, wt * du * dv, m) / sw
    cvv = np.bincount(inv, wt * dv * dv, m) / sw
    grouped = idx[np.argsort(inv, kind="stable")]
    start = np.concatenate([[0], np.cumsum(area.astype(int))])
    return Blobs(cls[roots], area, su, sv, cuu, cuv, cvv, n_cand, len(idx), w, grouped, start)


# ------------------------------------------------------------------------------------------------
# Detections
# ------------------------------------------------------------------------------------------------

@dataclass
class Detections:
    """What one frame shows, in the field frame (m, rad)."""

    ours: dict[int, Pose2D] = dc_field(default_factory=dict)   # id -> pose, only ids seen
    opponents: list[tuple[float, float]] = dc_field(default_factory=list)
    ball: Optional[tuple[float, float]] = None
    unpaired: list[tuple[float, float]] = dc_field(default_factory=list)  # our dots without a bar
    counts: dict[str, int] = dc_field(default_factory=dict)    # debug counters
    # detect(refine=False): per id the marker fit still to run (see refine_ours); empty once refined
    pending: dict[int, "_PendingFit"] = dc_field(default_factory=dict, repr=False, compare=False)


@dataclass(frozen=True)
class _PendingFit:
    plane: "_Plane"
    dot_uv: tuple[np.ndarray, np.ndarray]
    bar_uv: tuple[np.ndarray, np.ndarray]
    max_mismatch: float      # pixels: fit_max_mismatch x (dot + bar area)


class _Plane:
    """`camera.pixels_to_plane` at one height, with the homography inverted once
    per frame instead of once per call (the same arithmetic)."""

    def __init__(self, camera: CameraModel, z: float):
        self.Hinv = np.linalg.inv(camera.plane_homography(z))

    def __call__(self, uv) -> np.ndarray:
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        h = uv @ self.Hinv[:, :2].T + self.Hinv[:, 2]
        return h[:, :2] / h[:, 2:3]


def _in_area(blobs: Blobs, sel: np.ndarray, lo: int, hi: int) -> np.ndarray:
    return sel & (blobs.area >= lo) & (blobs.area <= hi)


def _major_axis(cuu, cuv, cvv) -> np.ndarray:
    """Unit eigenvectors (N,2) of the larger eigenvalue of [[cuu, cuv], [cuv, cvv]]."""
    ang = 0.5 * np.arctan2(2.0 * cuv, cuu - cvv)
    return np.column_stack([np.cos(ang), np.sin(ang)])


@functools.lru_cache(maxsize=8)
def _fit_grid(shift_range, shift_step, phi_range_deg, phi_step_deg, off, hw, hl):
    """The marker fit's grid, the same for every robot of every frame (computed once per parameters):
    (band, shifts, phis, cos(phis) (phi, 1), sin(phis) (phi, 1), shifts + bar offset (a, 1)).
    The arrays are shared: read only."""
    sh, ph = shift_range, math.radians(phi_range_deg)
    band = sh * math.sqrt(2.0) + math.hypot(off + hw, hl) * ph
    shifts = np.linspace(-sh, sh, 2 * max(1, int(round(sh / shift_step))) + 1)
    phis = np.linspace(-ph, ph, 2 * max(1, int(round(phi_range_deg / phi_step_deg))) + 1)
    out = (shifts, phis, np.cos(phis)[:, None], np.sin(phis)[:, None], (shifts + off)[:, None])
    for a in out:
        a.flags.writeable = False
    return (band,) + out


def _fit_markers(plane: "_Plane", p: VisionParams, fits: list[tuple["_PendingFit", Pose2D]]
                 ) -> list[tuple[float, float, float, float]]:
    """Fit of each robot's marker model (dot + bar) to its pixel masks, all robots of a frame at once.

    The camera point-samples the scene (the simulator's renderer does not
    anti-alias), so a pixel shows a marker iff its centre, mapped to the
    marker plane, lies inside it. For a candidate pose the model predicts the
    dot and bar masks; the cost is the number of pixels where prediction and
    observation differ. The estimate is the mean of the pose posterior
    exp(-fit_beta * cost) over a grid around the moment-based start: phi
    within +-fit_phi_range, the centre shifted by (a, b) along and across the
    starting heading within +-fit_shift_range. This reads the heading from the
    whole outline (both long edges and both ends of the bar, and the dot)
    instead of from two centroids 5 px apart, and a joint posterior mean (not
    a coordinate-wise optimum) because the binary cost has flat plateaus.

    Speed: only pixels whose centre lies within reach of the outline at the
    start pose can change state in the grid; the rest add a constant. With the
    centre shift (a, b) taken in the frame of each candidate heading, the
    bar's predicted mask at pixel i is A_i(a) * B_i(b), so its cost over the
    (a, b) grid is one small matrix product per phi. The dot's cost (and the
    final shift) use the starting heading's frame for every phi instead; the
    error of that is below shift * phi_range ~ 0.12 mm. The robots' windows
    are stacked into one pixel array (a robot index per pixel), so the
    elementwise work is one numpy call per step for the frame, not per robot
    (it was ~0.4 ms per robot, mostly call overhead; the costs are the same
    integers).

    The start is the centroid/axis estimate itself: a separate coarse heading
    search first (bar only) was tried and made the tail worse, since near
    axis-aligned bars the raster is consistent with two headings a few
    degrees apart and the coarse search can pick the wrong one.

    Returns per fit the posterior-mean pose (x, y, phi) and the minimum cost.
    """
    n = len(fits)
    if n == 0:
        return []
    band, shifts, phis, cos_phis, sin_phis, bar_shifts = _fit_grid(
        p.fit_shift_range, p.fit_shift_step, p.fit_phi_range, p.fit_phi_step,
        p.bar_offset, p.bar_width / 2, p.bar_length / 2)
    r, off, hw, hl = p.dot_radius, p.bar_offset, p.bar_width / 2, p.bar_length / 2
    # Each robot's window (its marker pixels' bounding box + 2 px), row-major, stacked.
    gu, gv, od_at, ob_at, sizes = [], [], [], [], []
    base = 0
    for fit, _ in fits:
        (du, dv), (bu, bv) = fit.dot_uv, fit.bar_uv
        u0, u1 = min(du.min(), bu.min()) - 2, max(du.max(), bu.max()) + 2
        v0, v1 = min(dv.min(), bv.min()) - 2, max(dv.max(), bv.max()) + 2
        nu, size = u1 - u0 + 1, (u1 - u0 + 1) * (v1 - v0 + 1)
        k = np.arange(size)
        gu.append(u0 + k % nu)
        gv.append(v0 + k // nu)
        od_at.append(base + (dv - v0) * nu + (du - u0))
        ob_at.append(base + (bv - v0) * nu + (bu - u0))
        sizes.append(size)
        base += size
    rid = np.repeat(np.arange(n), sizes)
    od = np.zeros(base, bool)
    od[np.concatenate(od_at)] = True
    ob = np.zeros(base, bool)
    ob[np.concatenate(ob_at)] = True
    xy = plane(np.column_stack([np.concatenate(gu), np.concatenate(gv)]))
    x0 = np.array([s.x for _, s in fits])
    y0 = np.array([s.y for _, s in fits])
    phi0 = np.array([s.phi for _, s in fits])
    cos0, sin0 = np.cos(phi0), np.sin(phi0)
    c0, s0 = cos0[rid], sin0[rid]
    rx, ry = xy[:, 0] - x0[rid], xy[:, 1] - y0[rid]
    al, ac = rx * c0 + ry * s0, ry * c0 - rx * s0     # in the frame of each robot's start heading

    # Dot: cost over the (a, b) grid, pixels near the circle only; summed per robot by a one-hot product.
    rr = np.hypot(al, ac)
    near = np.abs(rr - r) <= band
    const = np.bincount(rid[(od != (rr <= r)) & ~near], minlength=n)
    da = al[near][None, None, :] - shifts[:, None, None]
    db = ac[near][None, None, :] - shifts[None, :, None]
    miss = ((da * da + db * db <= r * r) != od[near]).astype(np.float32)          # (a, b, N)
    onehot = (rid[near][:, None] == np.arange(n)).astype(np.float32)               # (N, robot)
    dot_cost = np.moveaxis(miss @ onehot, 2, 0)                                    # (robot, a, b)
    # Bar: pixels near the box, cost per (phi, a, b) by matrix products over each robot's pixels.
    out = np.maximum(np.abs(al - off) - hw, np.abs(ac) - hl)
    near = np.abs(out) <= band
    const += np.bincount(rid[(ob != (out <= 0)) & ~near], minlength=n)
    bal, bac, bobs = al[near], ac[near], ob[near]
    bounds = np.searchsorted(rid[near], np.arange(n + 1))
    pa = bal * cos_phis + bac * sin_phis   # (phi, N): along the candidate heading, before the shift
    pb = bac * cos_phis - bal * sin_phis
    sgn = np.where(bobs, -1.0, 1.0).astype(np.float32)  # predicted on: +1 if not observed, -1 if observed
    A = (np.abs(pa[:, None, :] - bar_shifts) <= hw) * sgn                      # (phi, a, N), float32
    B = (np.abs(pb[:, :, None] - shifts) <= hl).astype(np.float32)             # (phi, N, b)
    cost = np.empty((n, len(phis), len(shifts), len(shifts)))
    for j in range(n):
        lo, hi = bounds[j], bounds[j + 1]
        cost[j] = np.matmul(A[:, :, lo:hi], B[:, lo:hi, :]) + (bobs[lo:hi].sum() + dot_cost[j] + const[j])

    # Posterior mean per robot.
    cmin = cost.min(axis=(1, 2, 3))
    w = np.exp(-p.fit_beta * (cost - cmin[:, None, None, None]))
    w /= w.sum(axis=(1, 2, 3), keepdims=True)
    dphi = (w.sum(axis=(2, 3)) * phis).sum(axis=1)
    a = (w.sum(axis=(1, 3)) * shifts).sum(axis=1)
    b = (w.sum(axis=(1, 2)) * shifts).sum(axis=1)
    return [(float(x0[j] + a[j] * cos0[j] - b[j] * sin0[j]), float(y0[j] + a[j] * sin0[j] + b[j] * cos0[j]),
             float(phi0[j] + dphi[j]), float(cmin[j])) for j in range(n)]


def detect(rgb: np.ndarray, camera: CameraModel, params: VisionParams = VisionParams(),
           our_team: str = "yellow", refine: bool = True) -> Detections:
    """Robots and ball in one overhead frame (see the module docstring).

    refine False leaves out the marker fit (step 6, about two thirds of the
    time): our poses are the centroid/axis start poses and `pending` holds
    the fits, which `refine_ours` runs. The vision node publishes the
    opponents and the ball in between, so their readers work while our
    poses are fitted."""
    if our_team not in TEAMS:
        raise ValueError(f"our_team must be one of {TEAMS}, got {our_team!r}")
    p = params
    blobs = find_blobs(rgb, p)
    cls = blobs.cls
    our_cls = _TEAM_CLASS[our_team]
    their_cls = _TEAM_CLASS[TEAMS[1] if our_team == TEAMS[0] else TEAMS[0]]
    dots = np.flatnonzero(_in_area(blobs, cls == our_cls, p.dot_min_area, p.dot_max_area))
    opp = np.flatnonzero(_in_area(blobs, cls == their_cls, p.dot_min_area, p.dot_max_area))
    bars = np.flatnonzero(_in_area(blobs, cls >= _ID0, p.bar_min_area, p.bar_max_area))
    balls = np.flatnonzero(_in_area(blobs, cls == _BALL, p.ball_min_area, p.ball_max_area))
    uv = np.column_stack([blobs.u, blobs.v])

    # Robot markers: all dots and bars in one homography call.
    rob = np.concatenate([dots, opp, bars])
    robot_plane = _Plane(camera, p.robot_marker_height)
    xy = robot_plane(uv[rob]) if len(rob) else np.zeros((0, 2))
    dot_xy, opp_xy, bar_xy = np.split(xy, [len(dots), len(dots) + len(opp)])

    # Pair our dots with bars: globally nearest admissible pairs first.
    ours: dict[int, Pose2D] = {}
    quality: dict[int, float] = {}
    pending: dict[int, _PendingFit] = {}
    paired_dots = np.zeros(len(dots), bool)
    dup = 0
    if len(dots) and len(bars):
        dist = np.linalg.norm(dot_xy[:, None, :] - bar_xy[None, :, :], axis=2)
        ii, jj = np.nonzero((dist >= p.bar_min_dist) & (dist <= p.bar_max_dist))
        order = np.argsort(dist[ii, jj], kind="stable")
        used_bar = np.zeros(len(bars), bool)
        # Bar axis endpoints (+-2 px along the major axis), to the plane in one call.
        ax = _major_axis(blobs.cuu[bars], blobs.cuv[bars], blobs.cvv[bars])
        ends = np.concatenate([uv[bars] - 2.0 * ax, uv[bars] + 2.0 * ax])
        ends_xy = robot_plane(ends)
        axis_xy = ends_xy[len(bars):] - ends_xy[:len(bars)]
        elong = blobs.elongation()[bars]
        for k in order:
            i, j = ii[k], jj[k]
            if paired_dots[i] or used_bar[j]:
                continue
            paired_dots[i] = used_bar[j] = True
            rid = int(cls[bars[j]]) - _ID0
            c = dot_xy[i]
            vec = bar_xy[j] - c
            phi = math.atan2(vec[1], vec[0])
            w = p.heading_axis_weight
            if w > 0.0 and elong[j] >= 1.5:  # a bar, not a blob cut down by occlusion
                nx, ny = -axis_xy[j, 1], axis_xy[j, 0]
                if nx * vec[0] + ny * vec[1] < 0.0:
                    nx, ny = -nx, -ny
                phi_ax = math.atan2(ny, nx)
                s = (1 - w) * math.sin(phi) + w * math.sin(phi_ax)
                co = (1 - w) * math.cos(phi) + w * math.cos(phi_ax)
                phi = math.atan2(s, co)
            q = abs(dist[i, j] - p.bar_offset)
            if rid in ours:  # the same id twice: keep the pair nearer the nominal offset
                dup += 1
                if q >= quality[rid]:
                    continue
            ours[rid] = Pose2D(float(c[0]), float(c[1]), math.remainder(phi, 2.0 * math.pi))
            quality[rid] = q
            if p.fit_markers:
                pending[rid] = _PendingFit(robot_plane, blobs.pixels_of(dots[i]), blobs.pixels_of(bars[j]),
                                           p.fit_max_mismatch * (blobs.area[dots[i]] + blobs.area[bars[j]]))

    ball = None
    if len(balls):
        round_ok = blobs.elongation()[balls] <= p.ball_max_elongation
        cand = balls[round_ok]
        if len(cand):
            best = cand[np.argmax(blobs.area[cand])]
            bx, by = camera.pixels_to_plane(uv[best:best + 1], p.ball_height)[0]
            ball = (float(bx), float(by))

    counts = {
        "candidates": blobs.n_candidates,
        "classified": blobs.n_classified,
        "blobs": len(blobs),
        "our_dots": len(dots),
        "opponent_dots": len(opp),
        "bars": len(bars),
        "ball_blobs": len(balls),
        "unpaired_dots": int((~paired_dots).sum()),
        "duplicate_ids": dup,
    }
    det = Detections(
        ours=dict(sorted(ours.items())),
        opponents=[(float(x), float(y)) for x, y in opp_xy],
        ball=ball,
        unpaired=[(float(x), float(y)) for x, y in dot_xy[~paired_dots]],
        counts=counts,
        pending=dict(sorted(pending.items())),
    )
    return refine_ours(det, params) if refine else det


def refine_ours(det: Detections, params: VisionParams) -> Detections:
    """Step 6 for the poses `detect(refine=False)` left pending: each fit that
    explains its pixels well enough (mismatch <= fit_max_mismatch x the
    marker's area; a marker cut by occlusion does not) replaces the start pose.
    params: the ones `detect` was given (no default, so that the fit grid and
    the mismatch limit cannot come from two different parameter sets)."""
    if not det.pending:
        return det
    ours = dict(det.ours)
    pending = list(det.pending.items())
    plane = pending[0][1].plane   # one per frame: every fit of detect() is at the robots' marker height
    if any(fit.plane is not plane for _, fit in pending):
        raise ValueError("refine_ours: the pending marker fits come from different frames (planes)")
    results = _fit_markers(plane, params, [(fit, ours[rid]) for rid, fit in pending])
    for (rid, fit), (fx, fy, fphi, miss) in zip(pending, results):
        if miss <= fit.max_mismatch:
            ours[rid] = Pose2D(fx, fy, math.remainder(fphi, 2.0 * math.pi))
    return replace(det, ours=ours, pending={})


# ------------------------------------------------------------------------------------------------
# Tracker
# ------------------------------------------------------------------------------------------------

@dataclass
class TrackState:
    """The tracker's output for one frame."""

    t: float
    ours: dict[int, Pose2D]                  # every id 0..n_ours-1; UNSEEN if lost > max_coast
    ours_age: dict[int, float]               # s since last seen (0 now; inf if never seen or lost)
    opponents: list[tuple[float, float]]     # fixed slots (stable order); (nan, nan) if empty
    opponents_age: list[float]               # per slot, s since last seen (inf if empty)
    ball: Optional[tuple[float, float]]      # only when seen this frame (the ball filter coasts)


class Tracker:
    """Identity across frames.

    Our robots are identified by their bar colour every frame; an id not seen
    keeps its last pose for up to `max_coast` seconds, then is UNSEEN (NaN).
    An id never seen is UNSEEN: the tracker never invents a robot.
    Opponents live in `n_opponents` slots; each frame's opponent positions are
    matched to the live slots by gated nearest neighbour (globally nearest
    pairs first, gate `opponent_gate`), unmatched positions take the lowest
    free slot, unmatched slots coast like our robots. A frame with a time
    earlier than the previous one (a replay or a reset) clears the state.
    """

    def __init__(self, params: VisionParams = VisionParams(), n_ours: int = ROBOTS_PER_TEAM,
                 n_opponents: int = ROBOTS_PER_TEAM):
        self.params = params
        self.n_ours = n_ours
        self.n_opponents = n_opponents
        self.reset()

    def reset(self) -> None:
        self.t: Optional[float] = None
        self._ours: dict[int, tuple[Pose2D, float]] = {}            # id -> (pose, t seen)
        self._opp: list[Optional[tuple[float, float, float]]] = [None] * self.n_opponents  # (x, y, t)

    def update(self, det: Detections, t: float) -> TrackState:
        """Both halves of one frame (update_opponents, then update_ours)."""
        opps, opp_age = self.update_opponents(det, t)
        ours, ages = self.update_ours(det, t)
        return TrackState(float(t), ours, ages, opps, opp_age, det.ball)

    def _begin(self, t: float) -> float:
        t = float(t)
        if self.t is not None and t < self.t:
            self.reset()
        self.t = t
        return t

    def update_ours(self, det: Detections, t: float) -> tuple[dict[int, Pose2D], dict[int, float]]:
        """Our robots of the frame at t: (pose per id, age per id)."""
        t = self._begin(t)
        coast = self.params.max_coast
        ours, ages = {}, {}
        for rid in range(self.n_ours):
            pose = det.ours.get(rid)
            if pose is not None and pose.valid:
                self._ours[rid] = (pose, t)
            held = self._ours.get(rid)
            if held is None:
                ours[rid], ages[rid] = UNSEEN, math.inf
            elif t - held[1] <= coast + 1e-9:
                ours[rid], ages[rid] = held[0], t - held[1]
            else:
                del self._ours[rid]
                ours[rid], ages[rid] = UNSEEN, math.inf
        return ours, ages

    def update_opponents(self, det: Detections, t: float) -> tuple[list[tuple[float, float]], list[float]]:
        """The opponents of the frame at t: (position per slot, age per slot); independent of our robots,
        so it can run before their marker fit."""
        t = self._begin(t)
        coast = self.params.max_coast
        # Opponents: expire old slots, then gated nearest-neighbour association.
        for s, tr in enumerate(self._opp):
            if tr is not None and t - tr[2] > coast + 1e-9:
                self._opp[s] = None
        pts = np.array([q for q in det.opponents if all(map(math.isfinite, q))], dtype=float).reshape(-1, 2)
        live = [s for s, tr in enumerate(self._opp) if tr is not None]
        taken = np.zeros(len(pts), bool)
        if len(pts) and live:
            prev = np.array([self._opp[s][:2] for s in live])
            d = np.linalg.norm(prev[:, None, :] - pts[None, :, :], axis=2)
            ii, jj = np.nonzero(d <= self.params.opponent_gate)
            matched_slot = set()
            for k in np.argsort(d[ii, jj], kind="stable"):
                s, j = live[ii[k]], jj[k]
                if s in matched_slot or taken[j]:
                    continue
                matched_slot.add(s)
                taken[j] = True
                self._opp[s] = (float(pts[j, 0]), float(pts[j, 1]), t)
        for j in np.flatnonzero(~taken):
            free = [s for s, tr in enumerate(self._opp) if tr is None]
            if not free:
                # No empty slot: a fresh detection beats a coasted track (after a
                # kickoff reset every opponent jumps beyond the gate at once).
                coasting = [s for s, tr in enumerate(self._opp) if tr is not None and tr[2] < t]
                if not coasting:
                    break  # more dots than opponents, all seen now: the extra ones are dropped
                free = [min(coasting, key=lambda s: self._opp[s][2])]
            self._opp[free[0]] = (float(pts[j, 0]), float(pts[j, 1]), t)
        opps = [(tr[0], tr[1]) if tr is not None else (NAN, NAN) for tr in self._opp]
        opp_age = [t - tr[2] if tr is not None else math.inf for tr in self._opp]
        return opps, opp_age
