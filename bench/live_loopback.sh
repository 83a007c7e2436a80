#!/usr/bin/env bash
# serve driven by replay over loopback, as separate processes, with a liblo OSC receiver:
# the figures of docs/performance.md ("Live"). Usage:
#   bench/live_loopback.sh [SECONDS] [RATE_HZ] [HANDS]     defaults: 60 240 right
#   bench/live_loopback.sh 600 1000 right,left             the 10-minute two-hand run
#   PIN=0 bench/live_loopback.sh ...    without CPU pinning (by default replay runs on core 0,
#                                        serve and the OSC receiver, at idle priority, on core 1:
#                                        see docs/performance.md)
#   SPIN=1 bench/live_loopback.sh ...   serve --spin (busy-polls core 1), the receiver on core 0,
#                                        busy-polling too (no wake-up inside serve's sendto)
#   SERVE_EXTRA="--osc-max-bytes 4096" bench/live_loopback.sh ...   more options for serve
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_RUN=${1:-60}; RATE=${2:-240}; HANDS=${3:-right}
BIN=build/release/fingertrack; SINK=build/release/bench/osc_sink
DIR=$(mktemp -d /tmp/fingertrack-live.XXXXXX)
PIN=${PIN:-1}; SPIN=${SPIN:-0}
SINK_CORE=1; SERVE_OPTS=(); SINK_OPTS=()
# A spinning serve leaves its core to nothing else: the receiver goes beside replay.
if [ "$SPIN" = 1 ]; then SINK_CORE=0; SERVE_OPTS=(--spin --warm-period "${WARM:-100}"); SINK_OPTS=(--spin); fi
on() { if [ "$PIN" = 1 ] && [ "$(nproc)" -ge 2 ]; then echo "taskset -c $1"; fi; }
takes=()
i=0
for side in ${HANDS//,/ }; do
  # Two hands of one person: side by side, 60 cm apart, each in its own 40 x 40 x 50 cm box.
  centre=$([ "$side" = right ] && echo "-0.3,1.1,0" || echo "0.3,1.1,0")
  "$BIN" synth --layout live5 --seconds 60 --seed $((31 + i)) --side "$side" --rate "$RATE" --centre "$centre" --volume 0.2,0.2,0.25 \
    -o "$DIR/$side.c3d" >/dev/null
  takes+=("$DIR/$side.c3d"); i=$((i + 1))
done
# The receiver runs SCHED_IDLE on serve's core: on a shared core its own parsing would
# otherwise preempt serve inside sendto and be counted as serve's latency.
$(on $SINK_CORE) $([ "$PIN" = 1 ] && [ "$SPIN" = 0 ] && echo "chrt -i 0") "$SINK" 27590 $((SECONDS_RUN + 8)) "${SINK_OPTS[@]}" > "$DIR/sink.txt" & SINK_PID=$!
$(on 0) "$BIN" replay "${takes[@]}" --rate "$RATE" --loop --command-port 27591 --data-port 27592 --duration $((SECONDS_RUN + 6)) > "$DIR/replay.txt" & REPLAY=$!
for _ in $(seq 600); do grep -q "^replay:" "$DIR/replay.txt" 2>/dev/null && break; sleep 0.1; done  # takes loaded, sockets open
$(on 1) "$BIN" serve --natnet 127.0.0.1 --command-port 27591 --data-port 27592 --hands "$HANDS" --osc 127.0.0.1:27590 --http off "${SERVE_OPTS[@]}" ${SERVE_EXTRA:-} \
  --duration "$SECONDS_RUN" --report "$DIR/report.json" > "$DIR/serve.txt"
wait $REPLAY $SINK_PID
echo "== $SECONDS_RUN s at $RATE Hz, hands $HANDS, pinned: $PIN, spin: $SPIN (work dir $DIR)"
head -1 "$DIR/serve.txt"; sed -n '2p' "$DIR/serve.txt"; tail -4 "$DIR/serve.txt" | head -2; tail -1 "$DIR/serve.txt"
cat "$DIR/replay.txt" | tail -1
cat "$DIR/sink.txt"
# Memory over the run: the RSS of the per-second status lines (first, middle, last).
awk -F'rss ' '/rss/ {split($2,a," "); r[n++]=a[1]} END {if (n) printf "rss MB: first %s, middle %s, last %s (%d samples)\n", r[0], r[int(n/2)], r[n-1], n}' "$DIR/serve.txt"
cat "$DIR/report.json"
