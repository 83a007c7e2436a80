#!/usr/bin/env bash
# serve --adapt-after end to end: a replayed take, the first 5 s recorded, `fingertrack adapt`
# run as a process of its own (with a small budget; 3 s alone, up to 20 s on a loaded machine, hence 45 s), the hand moved to the adapted model while
# every frame goes out. Usage: serve_adapt.sh FINGERTRACK WORKDIR
set -euo pipefail
BIN=$1; DIR=$2
rm -rf "$DIR"; mkdir -p "$DIR"; cd "$DIR"
fail() { echo "FAILED: $*"; exit 1; }
"$BIN" synth --layout live5 --seconds 20 --seed 41 --side right -o t.c3d >/dev/null
"$BIN" serve --replay t.c3d --command-port 25681 --data-port 25682 --http off --quiet --duration 45 --report report.json \
  --adapt-after 5 --adapt-dir ad --adapt-args "--budget-seconds 2 --hands 1 --simulate-takes '2' --simulate-seconds \"10\"" > serve.txt 2> serve.err
cat serve.err
grep -q '"state":"switched"' report.json || fail "not switched: $(cat report.json)"
grep -q '"model":\["ad/1-right/model"\]' report.json || fail "no model in the report"
sed -n 's/.*"switched_at_frame":\[\([0-9]*\)\].*/\1/p' report.json | awk '$1 < 1200 { exit 1 }' || fail "switched before 5 s: $(cat report.json)"
grep -q '"dropped":0' report.json || fail "frames dropped: $(cat report.json)"
in=$(sed -n 's/.*"frames_in":\([0-9]*\).*/\1/p' report.json); out=$(sed -n 's/.*"frames_out":\([0-9]*\).*/\1/p' report.json)
[ "$out" -ge $((in - 1)) ] || fail "$in frames in, $out out"
grep -q "adapt: switched to the adapted model: right at frame" serve.err || fail "no switch on the terminal"
# What was recorded and made stays: the take (five labelled tips and the rigid body), adapt's log, the model.
"$BIN" info ad/1-right/take.csv > info.txt
grep -q "Thumb_Tip" info.txt && grep -q "Pinky_Tip" info.txt && grep -q "Hand (id 1, pose from file): tracked in 100.0% of frames" info.txt || fail "the recorded take: $(cat info.txt)"
[ -s ad/1-right/adapt.log ] && [ -f ad/1-right/model/model.json ] && [ -f ad/1-right/model/calibration.json ] || fail "adapt's files: $(ls -R ad)"
grep -q "the take's fingertip labels" ad/1-right/adapt.log || fail "adapt did not use the recorded labels: $(head -3 ad/1-right/adapt.log)"
echo "adapted and switched: $in frames in, $out out"

# Nothing is overwritten, and what cannot be done says so.
if "$BIN" serve --replay t.c3d --command-port 25683 --data-port 25684 --http off --duration 1 --adapt-after 5 --adapt-dir ad > again.txt 2>&1; then fail "serve reused a non-empty --adapt-dir"; fi
grep -q "adapt-dir ad: exists and is not empty" again.txt || fail "unclear error: $(cat again.txt)"
if "$BIN" serve --replay t.c3d --command-port 25685 --data-port 25686 --http off --duration 1 --adapt-after 5 --adapt-dir ad2 --label-lag 100 > lag.txt 2>&1; then fail "serve took --adapt-after with --label-lag"; fi
grep -q "adapt-after and --label-lag together are not supported" lag.txt || fail "unclear error: $(cat lag.txt)"
# --adapt-args is split as a shell would (quotes kept together, the log quoting them back); an open quote is refused before serving.
grep -q "\-\-simulate-takes 2 --simulate-seconds 10" serve.err || fail "quotes of --adapt-args not taken off: $(cat serve.err)"
rc=0; "$BIN" serve --replay t.c3d --command-port 25683 --data-port 25684 --http off --duration 1 --adapt-after 5 --adapt-dir ad4 --adapt-args "--hand 'my hand.json" > quote.txt 2>&1 || rc=$?
[ "$rc" = 2 ] || fail "an open quote in --adapt-args: exit $rc"
grep -q "adapt-args: the ' at character 8 is not closed" quote.txt || fail "unclear error: $(cat quote.txt)"
[ ! -e ad4 ] || fail "ad4 made for a refused serve"
rc=0; "$BIN" serve --replay t.c3d --command-port 25683 --data-port 25684 --http off --duration 1 --adapt-after 5 --adapt-dir ad5 --adapt-args "--side=left" > own.txt 2>&1 || rc=$?
[ "$rc" = 2 ] && grep -q "adapt-args: --side is serve's to give" own.txt || fail "an option serve gives adapt, in --adapt-args: exit $rc, $(cat own.txt)"
# A failing adaptation leaves the hand on its model and says why.
"$BIN" serve --replay t.c3d --command-port 25687 --data-port 25688 --http off --quiet --duration 20 --report fail.json \
  --adapt-after 5 --adapt-dir ad3 --adapt-args "--budget-seconds -1" > fail.txt 2> fail.err
grep -q '"state":"failed"' fail.json || fail "not failed: $(cat fail.json)"
grep -q "adapt exited with" fail.err || fail "no reason: $(cat fail.err)"
grep -q '"dropped":0' fail.json || fail "frames dropped while failing"
echo "4 passed, 0 failed"
