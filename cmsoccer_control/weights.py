"""T_hat weights on disk (config/motion_weights.yaml): load and save. No ROS."""
from __future__ import annotations

import math
from pathlib import Path

import yaml

from cmsoccer_control.motion import TimeWeights

KEYS = ("w_d", "w_alpha", "w_gamma")


def load_weights(path) -> TimeWeights:
    """TimeWeights from a YAML file with w_d, w_alpha, w_gamma (all >= 0, finite)."""
    data = yaml.safe_load(Path(path).read_text()) or {}
    missing = [k for k in KEYS if k not in data]
    if missing:
        raise ValueError(f"{path}: missing {', '.join(missing)}")
    values = {k: float(data[k]) for k in KEYS}
    bad = [k for k, v in values.items() if not math.isfinite(v) or v < 0]
    if bad:
        raise ValueError(f"{path}: {', '.join(bad)} must be finite and >= 0")
    return TimeWeights(**values)


def save_weights(path, w: TimeWeights, comment: str = "") -> None:
    lines = [f"# {line}" for line in comment.splitlines()] if comment else []
    lines += [f"{k}: {getattr(w, k):.6g}" for k in KEYS]
    Path(path).write_text("\n".join(lines) + "\n")
