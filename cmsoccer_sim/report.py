"""A match report from a bag: a PNG of every trajectory and a text summary.

    python -m cmsoccer_sim.report bags/<run>.mcap [--out PREFIX]

Reads ground truth (/sim/truth/*), /game/state, /radio/tx and the frame
stamps from the bag; writes PREFIX.png (field to scale, robot and ball
trajectories coloured by time, goals marked) and PREFIX.txt (score,
possession, passes, shots, touches, radio commands per second per robot,
camera frames and how many the radio answered, and the latency of every
stage from the camera frame: p50 / p99 / max, see cmsoccer_sim.latency),
and prints the text.
"""
from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path

import numpy as np
from mcap.exceptions import McapError
from rclpy.serialization import deserialize_message

from cmsoccer_msgs_py import convert, radio, topics
from cmsoccer_msgs_py.bag import CLOCK_OFFSET_KEY, bag_custom_data, header_stamp_ns, import_type, read_bag
from cmsoccer_msgs_py.field import ROBOTS_PER_TEAM, TEAMS
from cmsoccer_sim import latency
from cmsoccer_sim.match_stats import match_stats

NS = convert.NS
TRUTH = ["/sim/truth/ball", "/sim/truth/yellow", "/sim/truth/blue", "/game/state", "/radio/tx", "/clock"]


def load(path) -> dict:
    """Per-frame arrays from a bag: t, ball (N,2), robots {team: (N,5,2)}, goals, radio, frames; and
    written: team -> stage -> {camera stamp: publish_time} (the stages' outputs, for the latency)."""
    types, ball, teams, games, packets, clock = {}, {}, {t: {} for t in TEAMS}, [], [], []
    stages_of = collections.defaultdict(list)  # topic -> [(team, stage)] whose output it is
    for team in TEAMS:
        for st, t in topics.latency_stages(team)[:-1]:
            stages_of[t.name].append((team, st))
    written = {team: {} for team in TEAMS}
    wanted = TRUTH + sorted(stages_of)
    for topic, type_name, data, log_ns, pub_ns in read_bag(path, wanted, publish_time=True):
        if topic in stages_of:
            ns = header_stamp_ns(data)
            if ns is not None:
                for team, st in stages_of[topic]:
                    written[team].setdefault(st, {}).setdefault(ns, pub_ns)
            if topic not in TRUTH:
                continue
        if topic not in types:
            types[topic] = import_type(type_name)
        msg = deserialize_message(data, types[topic])
        if topic == "/sim/truth/ball":
            ball[convert.ns_from_stamp(msg.header.stamp)] = (msg.pose.pose.position.x, msg.pose.pose.position.y)
        elif topic.startswith("/sim/truth/"):
            teams[topic.rsplit("/", 1)[1]][convert.ns_from_stamp(msg.header.stamp)] = [
                (p.position.x, p.position.y) for p in msg.poses]
        elif topic == "/game/state":
            games.append(convert.diagnostic_values(msg))
        elif topic == "/radio/tx":
            pkt, _ = radio.decode(bytes(msg.data))
            if pkt is not None:
                packets.append(pkt)
                written[pkt.team].setdefault("radio", {}).setdefault(pkt.stamp_ns, pub_ns)
        elif topic == "/clock":
            clock.append(convert.ns_from_stamp(msg.clock))
    stamps = sorted(set(ball) & set(teams["yellow"]) & set(teams["blue"]))
    if not stamps:
        raise ValueError(f"{path}: no ground truth (/sim/truth/*) recorded")
    robots = {t: np.array([teams[t][s] for s in stamps], dtype=float).reshape(len(stamps), ROBOTS_PER_TEAM, 2)
              for t in TEAMS}
    ours = max(TEAMS, key=lambda team: (sum(k.startswith("controller_") for k in written[team]),
                                        "radio" in written[team]))
    offset = bag_custom_data(path).get(CLOCK_OFFSET_KEY)
    return {"t": np.array(stamps) / NS, "ball": np.array([ball[s] for s in stamps]), "robots": robots,
            "games": games, "packets": packets, "frames": sorted(set(clock) | set(stamps)),
            "written": written[ours], "clock_offset_ns": int(offset) if offset else None}


def stage_latency(d: dict) -> tuple[str, dict]:
    """(reference, stage -> latencies in ms) from a bag's `load`: from exposure in real time (the
    sim's monotonic_at_sim_zero and the recorder's clock offset), else from the camera frame's
    publication (its camera_info, kept for every image_every-th frame); ('', {}) if neither is known
    or the bag has no clock offset: older recorders wrote header stamps as publish_time, and a
    recorder killed with SIGKILL never wrote its metadata record."""
    written = d.get("written") or {}
    if d.get("clock_offset_ns") is None:
        return "", {}
    zero = next((g for g in reversed(d["games"]) if "monotonic_at_sim_zero" in g), None)
    if zero is not None:
        exposure = (float(zero["monotonic_at_sim_zero"]), float(zero.get("real_time_factor", 1.0)),
                    d["clock_offset_ns"])
        return "exposure", latency.camera_latencies(written, exposure)
    if not written.get("camera"):
        return "", {}
    return "publication", latency.camera_latencies(written)


def goals(games) -> list[tuple[float, str]]:
    """(sim time, scoring team) from the score changes in /game/state."""
    out, prev = [], {"yellow": 0, "blue": 0}
    for g in games:
        for team in TEAMS:
            s = int(g.get(f"score_{team}", 0))
            if s > prev[team]:
                out.append((float(g.get("sim_time", 0)), team))
            prev[team] = s
    return out


def summary(d: dict) -> dict:
    st = match_stats(d["t"], d["ball"], d["robots"])
    last = d["games"][-1] if d["games"] else {}
    duration = max(st.duration, 1e-9)
    per_robot = collections.Counter()
    acks, full, answered = 0, 0, set()
    for p in d["packets"]:
        answered.add(p.stamp_ns)
        if p.ack_only:
            acks += 1
        else:
            full += 1
            per_robot.update(c.robot_id for c in p.commands)
    frames = len(d["frames"])
    return {
        "duration_s": round(st.duration, 2),
        "score": {t: int(last.get(f"score_{t}", 0)) for t in TEAMS},
        "goals": goals(d["games"]),
        "possession": {t: round(v, 3) for t, v in st.possession.items()},
        "touches": st.touches, "passes": st.passes, "passes_completed": st.passes_completed, "shots": st.shots,
        "radio_commands_per_s": {i: round(per_robot[i] / duration, 2) for i in range(ROBOTS_PER_TEAM)},
        "radio_packets": full, "radio_acks": acks,
        "camera_frames": frames, "frames_answered_by_radio": len(answered & set(d["frames"])),
        "lockstep_timeouts": int(last.get("lockstep_timeouts", 0)),
        "lockstep_start_waits": int(last.get("lockstep_start_waits", 0)),
        "latency": latency_summary(d),
    }


def latency_summary(d: dict) -> dict:
    ref, series = stage_latency(d)
    return {"reference": ref, "stages": {r[0]: {"n": r[1], "p50": float(r[2]), "p99": float(r[3]),
                                                "max": float(r[4])} for r in latency.latency_rows(series)}}


def text(s: dict) -> str:
    y, b = s["score"]["yellow"], s["score"]["blue"]
    lines = [f"score: yellow {y} - blue {b} in {s['duration_s']} sim s",
             "goals: " + (", ".join(f"{team} at {t:.1f} s" for t, team in s["goals"]) or "none"),
             f"possession: yellow {s['possession']['yellow']:.0%}, blue {s['possession']['blue']:.0%}"]
    for team in TEAMS:
        lines.append(f"{team}: {s['touches'][team]} touches, {s['passes'][team]} passes "
                     f"({s['passes_completed'][team]} completed), {s['shots'][team]} shots")
    lines.append("radio commands per second per robot: " +
                 ", ".join(f"{i}: {v}" for i, v in s["radio_commands_per_s"].items()))
    dropped = s["camera_frames"] - s["frames_answered_by_radio"]
    lines.append(f"camera frames: {s['camera_frames']}, answered by the radio: {s['frames_answered_by_radio']} "
                 f"({dropped} not answered); radio packets {s['radio_packets']}, ACK_ONLY {s['radio_acks']}; "
                 f"lockstep timeouts {s['lockstep_timeouts']}, start waits {s.get('lockstep_start_waits', 0)}")
    lat = s.get("latency") or {}
    if lat.get("stages"):
        lines.append(f"latency from the camera frame's {lat['reference']} to each stage's output "
                     f"(publish_time), ms: p50 / p99 / max (messages)")
        for st, v in lat["stages"].items():
            lines.append(f"  {st}: {v['p50']:.2f} / {v['p99']:.2f} / {v['max']:.2f} ({v['n']})")
    return "\n".join(lines)


def _segments(xy: np.ndarray, t: np.ndarray, jump: float = 0.15):
    """Line segments of one trajectory, broken at teleports (kickoff resets)."""
    seg = np.stack([xy[:-1], xy[1:]], axis=1)
    ok = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1) < jump
    ok &= np.all(np.isfinite(seg.reshape(len(seg), -1)), axis=1)
    return seg[ok], t[:-1][ok]


def plot(d: dict, s: dict, out_png) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    from cmsoccer_sim.drawing import draw_field
    fig, ax = plt.subplots(figsize=(11, 6.6))
    draw_field(ax)
    t = d["t"]
    norm = plt.Normalize(t[0], t[-1])
    for team, cmap in (("yellow", "autumn"), ("blue", "winter")):
        for i in range(ROBOTS_PER_TEAM):
            seg, ts = _segments(d["robots"][team][:, i], t)
            ax.add_collection(LineCollection(seg, cmap=cmap, norm=norm, array=ts, lw=0.8, alpha=0.55))
    seg, ts = _segments(d["ball"], t)
    lc = LineCollection(seg, cmap="viridis", norm=norm, array=ts, lw=2.2)
    ax.add_collection(lc)
    fig.colorbar(lc, ax=ax, fraction=0.03, pad=0.02, label="sim time (s), ball")
    for tg, team in s["goals"]:
        k = max(0, int(np.searchsorted(t, tg)) - 1)
        ax.plot(*d["ball"][k], marker="*", ms=18, color="gold" if team == "yellow" else "royalblue",
                mec="k", zorder=5)
        ax.annotate(f"{team} {tg:.0f} s", d["ball"][k], textcoords="offset points", xytext=(6, 6), fontsize=8)
    y, b = s["score"]["yellow"], s["score"]["blue"]
    ax.set_title(f"yellow {y} - blue {b} in {s['duration_s']:.0f} s; robots: yellow (autumn), blue (winter); "
                 f"ball (viridis); stars: goals", fontsize=9)
    fig.tight_layout()
    fig.savefig(out_png, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="report", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bag", help="an .mcap file recorded by bag_recorder")
    ap.add_argument("--out", help="output prefix (default: the bag's path without .mcap)")
    a = ap.parse_args(argv)
    try:
        d = load(a.bag)
    except (OSError, ValueError, McapError) as e:
        print(f"report: {a.bag}: {e}", file=sys.stderr)
        return 1
    s = summary(d)
    prefix = Path(a.out) if a.out else Path(a.bag).with_suffix("")
    txt = text(s)
    Path(f"{prefix}.txt").write_text(txt + "\n")
    plot(d, s, f"{prefix}.png")
    print(txt)
    print(f"wrote {prefix}.png and {prefix}.txt")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
