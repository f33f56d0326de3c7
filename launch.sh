#!/usr/bin/env bash
# ./launch.sh [options]: run the node graph as separate processes and record a bag.
set -euo pipefail

usage() {
  cat <<'USAGE'
usage: ./launch.sh [--duration S] [--seed N] [--clock realtime|lockstep] [--opponent POLICY]
                   [--selector S] [--team NAME:=VALUE ...] [--no-record] [--bags DIR] [--logs DIR] [--keep-going]
                   [--sched none|nice|rt] [--preset ideal|realistic] [--help]

Starts every node of the graph as its own process (logs per node under
runs/<UTC time>_<seed>/), plays until --duration sim seconds have passed,
prints the score and stops everything. Ctrl-C stops all nodes within 5 s.
Exits non-zero if any node died, naming it. Each node's exact command line is
written NUL-separated to <run folder>/<node>.cmd (to restart one by hand).

  --duration S    sim seconds to play (default 60; 0 = until Ctrl-C)
  --seed N        random seed (default 1)
  --clock MODE    realtime (default) or lockstep (as fast as the graph allows)
  --opponent P    none, static, goalie, defenders, chaser, mix (default)
  --selector S    team action selection: paper (default), always_shoot, pass_nearest
  --team N:=V     set the team node's parameter N to V over config/team.yaml
                  (repeatable; e.g. --team pressers:=2; not selector: use --selector;
                  not team: the graph plays yellow)
  --no-record     do not write a bag
  --bags DIR      folder for the bag (default bags/)
  --logs DIR      parent of the run folder (default runs/)
  --keep-going    a node that dies does not stop the others (fault injection);
                  still reported at the end, with a non-zero exit
  --sched S       CPU scheduling of the nodes (default: rt in real time, none in lockstep):
                  rt runs the sim (the camera) at SCHED_FIFO 15 (in lockstep
                  at 5) and the camera-to-radio path (vision_tracker, the
                  motion_controllers, radio_bridge) at 10, ahead of every
                  ordinary process and,
                  in real time, the nodes off it (ball_filter, team, bag_recorder)
                  at nice 10 (in lockstep at SCHED_FIFO 10 too); rt needs
                  CAP_SYS_NICE (without it: nice); nice only the nice 10 part; none
                  leaves all as started. docs/latency.md: what each measured.
  --preset P      the sim's fault preset: ideal (default, config/sim.yaml) or realistic
  --help          this text
USAGE
}

DURATION=60 SEED=1 CLOCK=realtime OPPONENT=mix RECORD=1 SELECTOR=paper BAGS="" LOGS="" KEEP_GOING=0 SCHED="" PRESET=""
TEAM_PARAMS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) DURATION="$2"; shift 2 ;;
    --seed) SEED="$2"; shift 2 ;;
    --clock) CLOCK="$2"; shift 2 ;;
    --opponent) OPPONENT="$2"; shift 2 ;;
    --selector) SELECTOR="$2"; shift 2 ;;
    --team)
      case "${2:-}" in
        selector:=*) echo "launch.sh: --team selector:=...: use --selector" >&2; exit 2 ;;
        team:=*) echo "launch.sh: --team team:=...: the graph plays yellow (controllers and bridge too)" >&2; exit 2 ;;
        [a-z_]*:=[!=]*) TEAM_PARAMS+=(-p "$2") ;;
        *) echo "launch.sh: --team takes NAME:=VALUE (a team node parameter), got '${2:-}'" >&2; exit 2 ;;
      esac
      shift 2 ;;
    --no-record) RECORD=0; shift ;;
    --bags) BAGS="$2"; shift 2 ;;
    --logs) LOGS="$2"; shift 2 ;;
    --keep-going) KEEP_GOING=1; shift ;;
    --sched) SCHED="$2"; shift 2 ;;
    --preset) PRESET="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "launch.sh: unknown option $1" >&2; usage >&2; exit 2 ;;
  esac
done
case "$CLOCK" in realtime|lockstep) ;; *) echo "launch.sh: --clock must be realtime or lockstep" >&2; exit 2 ;; esac
# lockstep gains nothing from priorities (it waits for the radio's answer) and SCHED_FIFO can starve
# the sim there: once (2026-12-15, a test suite running beside it) ball_filter and a controller spun at
# 95 % CPU for 10 minutes and the sim never ran. So rt is the default in real time only.
[ -z "$SCHED" ] && { [ "$CLOCK" = lockstep ] && SCHED=none || SCHED=rt; }
case "$SCHED" in none|nice|rt) ;; *) echo "launch.sh: --sched must be none, nice or rt" >&2; exit 2 ;; esac
case "$PRESET" in ""|ideal|realistic) ;; *) echo "launch.sh: --preset must be ideal or realistic" >&2; exit 2 ;; esac
if [ "$SCHED" = rt ] && ! chrt -f 1 true 2>/dev/null; then
  echo "launch.sh: --sched rt: SCHED_FIFO not permitted here (CAP_SYS_NICE); using --sched nice" >&2
  SCHED=nice
fi

source "$(dirname "$0")/scripts/bootstrap.sh"
BAGS="$(realpath -m "${BAGS:-$ROOT/bags}")" LOGS="$(realpath -m "${LOGS:-$ROOT/runs}")"
cd "$ROOT"
RUN="$LOGS/$(date -u +%Y%m%dT%H%M%SZ)_$SEED"
n=1; while [ -e "$RUN" ]; do RUN="$LOGS/$(date -u +%Y%m%dT%H%M%SZ)_${SEED}_$n"; n=$((n + 1)); done
mkdir -p "$RUN"
echo "launch.sh: run folder $RUN (ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-0})"

# Job control: each node runs in its own process group, so its SIGINT is not
# ignored (bash ignores it for background jobs otherwise) and Ctrl-C reaches
# this script alone, which then stops the nodes in order.
set -m
declare -A PIDS=() DEAD=()
ORDER=()
DIED=()
STOPPING=0
off_path() { # off_path NAME: a node whose output is not on the camera-to-radio path
  case "$1" in ball_filter|team|bag_recorder) return 0 ;; esac
  return 1
}
fifo_of() { # fifo_of NAME: node NAME's SCHED_FIFO priority under --sched rt (nothing: none). The node
  # takes it itself (the runner, CMSOCCER_SCHED) once it is constructed: set at the process's start,
  # the imports ran at it, seconds of CPU per node on a slow machine, and starved every ordinary
  # process, this script's stop loop included. NAME.cmd stays the plain command line (a node
  # restarted from it runs at the ordinary priority).
  # (lockstep: the nodes off the path keep the path's priority; lockstep waits only for the radio,
  # and at nice 10 the team then made decisions for 13 % of the frames, 178 ms late)
  [ "$SCHED" = rt ] || return 0
  if [ "$CLOCK" = realtime ] && off_path "$1"; then return 0; fi  # at nice 10 (set_nice)
  case "$CLOCK:$1" in
    # real time: the sim above the path. It is the camera, and a frame rendered late is exposed late
    # for every stage after it (at 5, below the path, on 2 slow cores 26-28 % of the frames left more
    # than a frame period late and end to end p99 was 0.5-0.8 s; at 15: 0-1 % and 24-61 ms; docs/latency.md).
    # Lockstep waits for the path's answer anyway: there it stays at 5, as measured.
    realtime:sim) echo 15 ;;
    lockstep:sim) echo 5 ;;
    *) echo 10 ;;
  esac
}
set_nice() { # set_nice NAME PID: the nodes off the path at nice 10 in real time (--sched nice or rt), at
  # once (before python starts its threads, which inherit it)
  if [ "$SCHED" != none ] && [ "$CLOCK" = realtime ] && off_path "$1"; then renice -n 10 -p "$2" >/dev/null; fi
}
start() { # start NAME MODULE ARGS...: one node, one process, one log, its command line in NAME.cmd
  local name="$1" module="$2"; shift 2
  local fifo; fifo=$(fifo_of "$name")
  printf '%s\0' python -m "$module" --ros-args "$@" >"$RUN/$name.cmd"
  CMSOCCER_SCHED="${fifo:+fifo:$fifo}" python -m "$module" --ros-args "$@" >"$RUN/$name.log" 2>&1 &
  PIDS[$name]=$!
  set_nice "$name" "$!" || echo "launch.sh: could not set the --sched $SCHED priority of $name" >&2
  ORDER+=("$name")
  echo "launch.sh: started $name (pid ${PIDS[$name]}, log $RUN/$name.log)"
}

all_pids() { # every node started so far, once: by name, and any job a signal caught between fork and bookkeeping
  local n p  # (no pipeline here: `jobs` in a pipeline's subshell lists nothing)
  local -A seen=()
  for p in "${PIDS[@]}" $(jobs -p); do
    [ -n "${seen[$p]:-}" ] && continue
    seen[$p]=1
    echo "$p"
  done
}
stop_all() {
  STOPPING=1
  local n p alive
  for p in $(all_pids); do kill -INT "$p" 2>/dev/null || true; done
  for i in $(seq 50); do  # up to 5 s for a clean exit
    alive=0
    for p in $(all_pids); do kill -0 "$p" 2>/dev/null && alive=1; done
    [ $alive = 0 ] && return 0  # (a bare return in a trap would return the interrupted wait's 130)
    # after 2 s the SIGINT again: one that lands while Python is still importing can be swallowed
    # ("Exception ignored in ... KeyboardInterrupt" from a weakref callback; the node then started
    # and ran until the SIGKILL, 1 Ctrl-C in 20 on 17 Dec). A node already in the runner only sets
    # its stop flag again, or ignores it while it is being destroyed.
    if [ "$i" = 20 ]; then for p in $(all_pids); do kill -INT "$p" 2>/dev/null || true; done; fi
    sleep 0.1
  done
  for n in "${ORDER[@]}"; do
    if kill -0 "${PIDS[$n]}" 2>/dev/null; then
      echo "launch.sh: $n did not stop within 5 s: killed" >&2
      kill -KILL "${PIDS[$n]}" 2>/dev/null || true
    fi
  done
  for p in $(jobs -p); do kill -KILL "$p" 2>/dev/null || true; done
}
finish() { # wait for every node, print the score and the bag, exit (non-zero if a node died)
  trap - INT TERM
  local n
  for n in "${ORDER[@]}"; do wait "${PIDS[$n]}" 2>/dev/null || true; done
  grep -h "final score" "$RUN/sim.log" 2>/dev/null | sed 's/.*duration/launch.sh: duration/' || true
  if [ $RECORD = 1 ] && [ -f "$RUN/bag_recorder.log" ]; then
    BAG=$(sed -n 's/.*recording [0-9]* topics to \([^ ]*\.mcap\).*/\1/p' "$RUN/bag_recorder.log" | head -n1)
    if [ -n "$BAG" ] && [ -f "$BAG" ]; then
      echo "launch.sh: bag $BAG ($(du -h "$BAG" | cut -f1)); report: python -m cmsoccer_sim.report $BAG"
    fi
  fi
  if [ ${#DIED[@]} -gt 0 ]; then
    echo "launch.sh: node(s) died: ${DIED[*]} (see their logs in $RUN)" >&2
    exit 1
  fi
  echo "launch.sh: done; logs in $RUN"
  exit 0
}
# Installed before the first node starts: a Ctrl-C during start-up stops the
# nodes already running (they are in their own process groups: without the
# trap they would outlive this script, and the recorder's bag stay unfinished).
trap 'echo; echo "launch.sh: stopping"; stop_all; finish' INT TERM

# The graph: one process per node, every node but the sim on sim time. The
# sim starts last, after the others had time to discover each other, so no
# early frame is lost (and the recorder sees the match from its first frame).
ST=(-p use_sim_time:=true)
# Lockstep: every node acts on frame k only with all of frame k's inputs (the team waits for the ball
# filter's answer, a controller for the team's targets of frame k-1, the radio for all five commands),
# however long the machine takes, so that the same seed plays the same match; in real time they act on
# what has arrived (config/*.yaml). The waits overlap (the radio's deadline starts with the frame, as
# the controllers' waits do), so the radio's deadline plus the vision's time stays under the sim's
# lockstep_timeout. Long, because a wait that runs out lets timing in again: at 0.25 s, in a 10-minute
# match beside two busy processes, the team once timed out waiting for the ball filter's answer to the
# first frame of play (cause not traced). A dead node then costs about 1 s a frame.
SYNC=() DEADLINE=() LOCKSTEP=()
[ "$CLOCK" = lockstep ] && SYNC=(-p sync_wait:=0.75) DEADLINE=(-p frame_deadline:=1.0) LOCKSTEP=(-p lockstep_timeout:=1.5)
if [ $RECORD = 1 ]; then
  start bag_recorder cmsoccer_control.bag_recorder_node --params-file config/bag_recorder.yaml "${ST[@]}" \
    -p folder:="$BAGS" -p seed:="$SEED"
fi
start vision_tracker cmsoccer_control.vision_tracker_node --params-file config/vision_tracker.yaml "${ST[@]}"
start ball_filter cmsoccer_control.ball_filter_node --params-file config/ball_filter.yaml "${ST[@]}"
for i in 0 1 2 3 4; do
  start "motion_controller_$i" cmsoccer_control.motion_controller_node --params-file config/motion_controller.yaml \
    "${ST[@]}" "${SYNC[@]}" -r __ns:=/yellow/robot_$i -p robot_id:=$i
done
start team cmsoccer_control.team_node --params-file config/team.yaml "${ST[@]}" "${SYNC[@]}" -p selector:="$SELECTOR" \
  ${TEAM_PARAMS[@]+"${TEAM_PARAMS[@]}"}
start radio_bridge cmsoccer_control.radio_bridge_node --params-file config/radio_bridge.yaml "${ST[@]}" "${DEADLINE[@]}"
sleep 2 & wait $!  # `wait` returns at once on a signal (a foreground sleep would delay the trap)
# The graph's links, each with a publisher and this many subscribers (the recorder takes every topic):
# the sim starts only once all are discovered, so that no node misses a first message (in one lockstep
# run the team lost the ball filter's first answer and the match went another way).
R=$RECORD
LINKS="/vision/ball:$((1 + R)) /vision/blue:$((7 + R)) /vision/yellow:$((8 + R)) /ball/state:$((1 + R))"
LINKS+=" /ball/prediction:$((1 + R))"
for i in 0 1 2 3 4; do LINKS+=" /yellow/robot_$i/target:$((1 + R)) /yellow/robot_$i/cmd_vel:$((1 + R))"; done
start sim cmsoccer_sim.sim_node --params-file config/sim.yaml \
  -p duration:="$DURATION" -p seed:="$SEED" -p clock:="$CLOCK" -p opponent:="$OPPONENT" -p start_delay:=1.0 \
  -p start_links:="$LINKS" "${LOCKSTEP[@]}" ${PRESET:+-p preset:="$PRESET"}

# Wait for the sim to finish (duration reached) or for any node to die; with
# --keep-going only the sim ending (or a signal) stops the graph.
while [ $STOPPING = 0 ]; do
  if ! kill -0 "${PIDS[sim]}" 2>/dev/null; then break; fi
  for n in "${ORDER[@]}"; do
    if [ -z "${DEAD[$n]:-}" ] && ! kill -0 "${PIDS[$n]}" 2>/dev/null; then
      DEAD[$n]=1; DIED+=("$n")
      [ $KEEP_GOING = 1 ] && echo "launch.sh: $n died (--keep-going: the others keep running)" >&2
    fi
  done
  [ ${#DIED[@]} -gt 0 ] && [ $KEEP_GOING = 0 ] && break
  sleep 0.2
done
if [ $STOPPING = 0 ]; then
  if [ ${#DIED[@]} -eq 0 ] || [ $KEEP_GOING = 1 ]; then  # the sim ended: its duration, or a crash
    sim_rc=0; wait "${PIDS[sim]}" 2>/dev/null || sim_rc=$?
    [ $sim_rc -ne 0 ] && DIED+=("sim (exit $sim_rc)")
  fi
  stop_all
fi
finish
