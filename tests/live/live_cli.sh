#!/usr/bin/env bash
# replay and serve as separate processes over loopback, as a lab runs them, with liblo's
# oscdump as the OSC receiver. Usage: live_cli.sh FINGERTRACK WORKDIR
set -euo pipefail
BIN=$1; DIR=$2
mkdir -p "$DIR"; cd "$DIR"
fail() { echo "FAILED: $*"; exit 1; }
# Nothing outlives the test, even when it is stopped (a leftover oscdump would hold the port).
trap 'kill $(jobs -p) 2>/dev/null || true' EXIT INT TERM
"$BIN" synth --layout live5 --seconds 10 --seed 11 --side right -o right.c3d >/dev/null
"$BIN" synth --layout live5 --seconds 10 --seed 12 --side left -o left.c3d >/dev/null

# Multicast (Motive's default), two hands, NatNet 4.3 (Motive 3's: rotation offsets in the
# model definitions, 4.1's byte counts).
timeout 60 oscdump -L 25590 > osc.txt & OSC=$!
"$BIN" replay right.c3d left.c3d --natnet-version 4.3 --rate 480 --loop --command-port 25591 --data-port 25592 --duration 8 > replay.txt & REPLAY=$!
sleep 0.5
# discover finds it (sent to the host, as --broadcast allows) and says how to connect.
# A replay needs a moment to read its takes (seconds on a loaded machine): asked until it answers.
answers() {  # command port -> discover.txt; fails after 20 tries
  for _ in $(seq 20); do "$BIN" discover --broadcast 127.0.0.1 --command-port "$1" --wait 0.5 > discover.txt && return 0; done
  return 1
}
answers 25591 || fail "discover found nothing: $(cat discover.txt)"
grep -q "127.0.0.1:25591  fingertrack replay .* NatNet 4.3  multicast 239.255.42.99, data port 25592" discover.txt || fail "discover: $(cat discover.txt)"
grep -q "fingertrack serve --natnet 127.0.0.1 --command-port 25591 --data-port 25592" discover.txt || fail "discover gave no serve command"
"$BIN" serve --natnet 127.0.0.1 --command-port 25591 --data-port 25592 --hands right,left --osc 127.0.0.1:25590 --http off \
  --duration 3 --report report.json > serve.txt
kill $OSC $REPLAY 2>/dev/null || true; wait 2>/dev/null || true
cat serve.txt
grep -q "frames in [0-9]* out [0-9]* dropped 0" serve.txt || fail "no status line with 0 dropped"
frames=$(sed -n 's/.*"frames_in":\([0-9]*\).*/\1/p' report.json)
[ "${frames:-0}" -gt 1000 ] || fail "only ${frames:-0} frames in"
grep -q '"dropped":0' report.json || fail "frames dropped: $(cat report.json)"
grep -q '"natnet":"4.3"' report.json || fail "not NatNet 4.3: $(cat report.json)"
grep -q '"transport":"multicast"' report.json || fail "not multicast"
grep -q " /fingertrack/right/joint/Thumb_CMC fff " osc.txt || fail "no /fingertrack/right/joint/Thumb_CMC in oscdump's output"
grep -q " /fingertrack/left/joint/Index_Tip fff " osc.txt || fail "no left Index_Tip"
grep -q " /fingertrack/left/joint/Index_Tip/rot ffff " osc.txt || fail "no left Index_Tip rotation"
grep -q " /fingertrack/frame iiii " osc.txt || fail "no frame header"
grep -q " /fingertrack/time t " osc.txt || fail "no time tag"
grep -q " /fingertrack/right/flags i " osc.txt || fail "no flags"
grep -q " /fingertrack/right/finger/Pinky fi " osc.txt || fail "no finger message"
grep -q '"largest_bundle_bytes":[0-9]\{3,4\}' report.json || fail "no bundle size in the report"
sed -n 's/.*"largest_bundle_bytes":\([0-9]*\).*/\1/p' report.json | awk '$1 > 1472 { exit 1 }' || fail "a bundle over 1,472 bytes"
echo "multicast: $frames frames, $(grep -c ' /fingertrack/frame ' osc.txt) OSC frames received by oscdump"

# Unicast, as Motive's Unicast setting: the client follows the server info; NatNet 3.0. serve
# busy-polls with warm-ups (the OSC target need not listen: warm-ups never reach it), and
# labels with a 250 ms lag: every frame but the last 60 (at 240 Hz) goes out.
"$BIN" replay right.c3d --unicast --natnet-version 3.0 --rate 240 --loop --command-port 25593 --data-port 25594 --duration 6 > replay2.txt & REPLAY=$!
answers 25593 || fail "the unicast replay does not answer: $(cat discover.txt)"
"$BIN" serve --natnet 127.0.0.1 --command-port 25593 --data-port 25594 --http off --duration 2 --quiet --report report2.json \
  --spin --warm-period 200 --osc 127.0.0.1:25597 --label-lag 250 > serve2.txt
kill $REPLAY 2>/dev/null || true; wait 2>/dev/null || true
grep -q '"transport":"unicast"' report2.json || fail "not unicast: $(cat report2.json)"
grep -q '"natnet":"3.0"' report2.json || fail "not NatNet 3.0"
frames=$(sed -n 's/.*"frames_in":\([0-9]*\).*/\1/p' report2.json)
[ "${frames:-0}" -gt 300 ] || fail "unicast: only ${frames:-0} frames"
grep -q '"thread":"busy-polling"' report2.json || fail "not busy-polling: $(cat report2.json)"
warm=$(sed -n 's/.*"warm_sends":\([0-9]*\).*/\1/p' report2.json)
[ "${warm:-0}" -gt 1000 ] || fail "spinning: only ${warm:-0} warm-ups in 2 s"
grep -q '"label_lag_ms":250' report2.json || fail "no label lag in the report: $(cat report2.json)"
out=$(sed -n 's/.*"frames_out":\([0-9]*\).*/\1/p' report2.json)
# (one frame may be in flight when serve stops: frames_in counts it, frames_out not yet)
[ "$out" -le $((frames - 60)) ] && [ "$out" -ge $((frames - 61)) ] || fail "with a 60-frame label lag: $out frames out of $frames"
echo "unicast: $frames frames, $warm warm-ups, $out out with the label lag"

# Errors a user can make.
if "$BIN" serve --natnet 127.0.0.1 --command-port 25595 --data-port 25596 --http off --duration 1 > none.txt 2>&1; then fail "serve without a server succeeded"; fi
grep -q "no NatNet server answered at 127.0.0.1:25595" none.txt || fail "unclear error: $(cat none.txt)"
if "$BIN" replay right.c3d --natnet-version 5.0 > bad.txt 2>&1; then fail "replay accepted NatNet 5.0"; fi
grep -q "not supported" bad.txt || fail "unclear error: $(cat bad.txt)"
if "$BIN" serve --natnet 127.0.0.1 --osc nonsense --http off > bad2.txt 2>&1; then fail "serve accepted a bad OSC target"; fi
grep -q "expected HOST:PORT" bad2.txt || fail "unclear error: $(cat bad2.txt)"
if "$BIN" serve --natnet 127.0.0.1 --hands right,up --http off > bad3.txt 2>&1; then fail "serve accepted a hand 'up'"; fi
grep -qF -- "--hands: 'up' is not a hand: expected right or left" bad3.txt || fail "unclear error: $(cat bad3.txt)"
echo "3 passed, 0 failed"
