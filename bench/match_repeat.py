"""Does a seeded lockstep match of the whole graph repeat? Two runs of ./launch.sh, message by message.

    python bench/match_repeat.py [--minutes 1] [--seed 1] [--selector paper] [--load N] [--team k=v ...]
    python bench/match_repeat.py --compare A.mcap B.mcap      (two bags recorded before, e.g. by bench/match.py)

Plays the same lockstep match twice, one after the other (./launch.sh --clock
lockstep, separate processes, recorded); with --load N the second run has N
busy processes beside it, so that it meets other timings. Then reads both bags and,
topic by topic, compares the decoded messages of each stamp (radio packets by the
camera frame they answer; /game/state is left out: it carries wall-time figures; so
are the camera images: the recorder keeps 1 frame in 3 counted from when it joined,
and the truth they are rendered from is compared). Prints per topic the
messages compared, how many differ and the sim time of the first that does, both
scores, and the counters that could have let timing in: lockstep timeouts and start
waits (the sim), sync timeouts (team and controllers, `sync_wait`) and deadline
flushes (the radio bridge, `frame_deadline`). Exit status 0 if every message the
two runs share is identical (messages only one run has are counted and shown, not
judged: the recorder may join a frame late, and the sim may publish one more frame as
the graph stops), 1 if one differs, 3 if a run failed.
"""
from __future__ import annotations

import argparse
import math
import multiprocessing
import re
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

from common import ROOT, progress, table  # noqa: I001

from rclpy.serialization import deserialize_message

from cmsoccer_msgs_py import bag, radio, topics

SKIP = {topics.GAME_STATE.name, topics.CAMERA_IMAGE.name, topics.CAMERA_INFO.name}
RADIO = {topics.RADIO_TX.name, topics.RADIO_TX_OPPONENT.name}


def canonical(value):
    """A message as nested tuples that compare equal when the message is the same (NaN equals NaN;
    CDR padding, which differs between runs, is not part of it)."""
    if hasattr(value, "get_fields_and_field_types"):
        return tuple(canonical(getattr(value, f)) for f in value.get_fields_and_field_types())
    if isinstance(value, float):
        return "nan" if math.isnan(value) else value
    if isinstance(value, (bytes, bytearray)):
        return bytes(value)
    if hasattr(value, "tobytes"):           # array.array, numpy arrays
        return value.tobytes()
    if isinstance(value, (list, tuple)):
        return tuple(canonical(v) for v in value)
    return value


def messages(path) -> dict[str, dict]:
    """topic -> {(stamp ns or None, index among that stamp's messages): canonical message}."""
    out: dict[str, dict] = defaultdict(dict)
    counts: dict = defaultdict(int)
    types: dict = {}
    for topic, type_name, data, _ in bag.read_bag(path):
        if topic in SKIP:
            continue
        if type_name not in types:
            types[type_name] = bag.import_type(type_name)
        msg = deserialize_message(data, types[type_name])
        if topic in RADIO:
            value, _ = radio.decode(bytes(msg.data))
            st = value.stamp_ns if value is not None else None
        else:
            st = bag.header_stamp_ns(data) if bag.stamped(type_name) else None
            value = canonical(msg)
        key = (topic, st)
        out[topic][(st, counts[key])] = value
        counts[key] += 1
    return out


def compare(a: dict, b: dict) -> list[dict]:
    """Per topic: messages in both runs, how many differ, the stamp (s) of the first that does."""
    rows = []
    for topic in sorted(set(a) | set(b)):
        x, y = a.get(topic, {}), b.get(topic, {})
        common = sorted(set(x) & set(y), key=lambda k: (k[0] if k[0] is not None else -1, k[1]))
        diff = [k for k in common if x[k] != y[k]]
        first = None
        if diff:
            st, i = diff[0]
            first = st / 1e9 if st is not None else f"message {i}"
        rows.append(dict(topic=topic, only_a=len(x) - len(common), only_b=len(y) - len(common),
                         common=len(common), differ=len(diff), first=first))
    return rows


def counters(run_dir: Path) -> dict:
    """The counters the nodes log when they stop (the team and five controllers: sync timeouts; the
    radio bridge: deadline flushes), summed; a node that did not log its line (killed) shows as
    "n + ? (k of 6 logged)"."""
    sync, flushes, n_sync, n_radio = 0, 0, 0, 0
    for log in run_dir.glob("*.log"):
        text = log.read_text(errors="replace")
        for m in re.finditer(r"sync_wait \S+ s: timeouts (\d+)", text):
            sync, n_sync = sync + int(m.group(1)), n_sync + 1
        for m in re.finditer(r"stats: (.*)", text):
            n_radio += 1
            f = re.search(r"deadline_flushes (\d+)", m.group(1))
            flushes += int(f.group(1)) if f else 0
    return {"sync timeouts": sync if n_sync == 6 else f"{sync} + ? ({n_sync} of 6 logged)",
            "deadline flushes": flushes if n_radio == 1 else f"{flushes} + ? (radio bridge did not log)",
            "lockstep timeouts": None, "start waits": 0}


def play(minutes: float, seed: int, selector: str, extra: list[str]) -> dict:
    cmd = [str(ROOT / "launch.sh"), "--clock", "lockstep", "--duration", str(minutes * 60), "--seed", str(seed),
           "--selector", selector, *extra]
    t0 = time.monotonic()
    out = subprocess.run(cmd, capture_output=True, text=True)
    bag_m = re.search(r"launch.sh: bag (\S+\.mcap)", out.stdout)
    run_m = re.search(r"launch.sh: run folder (\S+)", out.stdout)
    score = re.search(r"final score yellow (\d+) - blue (\d+); lockstep timeouts (\d+)(?: \(and (\d+) start waits\))?",
                      out.stdout + out.stderr)
    if out.returncode != 0 or not bag_m or not run_m:
        print(out.stdout[-2000:], out.stderr[-2000:], file=sys.stderr)
        raise SystemExit(3)
    c = counters(Path(run_m.group(1)))
    if score:
        c["lockstep timeouts"], c["start waits"] = int(score.group(3)), int(score.group(4) or 0)
    return dict(bag=bag_m.group(1), score=f"{score.group(1)}-{score.group(2)}" if score else "?",
                wall=time.monotonic() - t0, **c)


def _spin(stop) -> None:
    x = 0
    while not stop.is_set():
        x = (x * 1103515245 + 12345) & 0xFFFFFFFF


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--selector", default="paper")
    ap.add_argument("--load", type=int, default=0, help="busy processes beside the second run")
    ap.add_argument("--team", nargs="+", action="extend", default=[], help="team parameters k=v for both runs")
    ap.add_argument("--compare", nargs=2, metavar="BAG", help="only compare these two bags")
    a = ap.parse_args()
    if a.compare:
        progress("reading both bags")
        return report(compare(messages(a.compare[0]), messages(a.compare[1])))
    extra = [x for kv in a.team for x in ("--team", kv.replace("=", ":=", 1))]
    runs = []
    for i in (1, 2):
        load = a.load if i == 2 else 0
        progress(f"run {i}: {a.minutes:g} sim minutes, seed {a.seed}, {a.selector}"
                 + (f", beside {load} busy processes" if load else ""))
        stop = multiprocessing.Event()
        hogs = [multiprocessing.Process(target=_spin, args=(stop,), daemon=True) for _ in range(load)]
        for h in hogs:
            h.start()
        try:
            r = play(a.minutes, a.seed, a.selector, extra)
        finally:
            stop.set()
            for h in hogs:
                h.join()
        r["load"] = load
        progress(f"run {i}: {r['score']} in {r['wall']:.0f} s wall, bag {r['bag']}")
        runs.append(r)
    progress("reading both bags")
    rows = compare(messages(runs[0]["bag"]), messages(runs[1]["bag"]))
    print(table(["run", "busy processes beside", "score", "lockstep timeouts", "start waits", "sync timeouts",
                 "deadline flushes", "wall s", "bag"],
                [[i + 1, r["load"], r["score"], r["lockstep timeouts"], r["start waits"], r["sync timeouts"],
                  r["deadline flushes"], f"{r['wall']:.0f}", r["bag"]] for i, r in enumerate(runs)]))
    print()
    return report(rows)


def report(rows: list[dict]) -> int:
    """Print the per-topic table and the verdict; 0 if identical."""
    print(table(["topic", "compared", "differ", "first difference (sim s)", "only in run 1", "only in run 2"],
                [[r["topic"], r["common"], r["differ"], "" if r["first"] is None else
                  (f"{r['first']:.3f}" if isinstance(r["first"], float) else r["first"]), r["only_a"], r["only_b"]]
                 for r in rows]))
    same = all(r["differ"] == 0 for r in rows)
    alone = sum(r["only_a"] + r["only_b"] for r in rows)
    print(f"\n{'identical' if same else 'DIFFERENT'}: {sum(r['common'] for r in rows)} messages compared on "
          f"{len(rows)} topics; {sum(r['differ'] for r in rows)} differ; {alone} in one run only (the "
          "recorder joining late, or a last frame published as the graph stopped: see the table)")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
