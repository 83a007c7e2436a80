#!/usr/bin/env bash
# Runs a command and passes only when it exits 0 and its output (stdout and stderr) matches
# the extended regular expression, across lines: ctest's PASS_REGULAR_EXPRESSION alone would
# pass a command that printed the expected text and then failed.
#   expect_output.sh REGEX COMMAND [ARG...]
set -u
re=$1; shift
out=$("$@" 2>&1); rc=$?
printf '%s\n' "$out"
[ "$rc" -eq 0 ] || { echo "FAILED: exit status $rc: $*"; exit 1; }
printf '%s' "$out" | grep -Ezq -- "$re" || { echo "FAILED: the output does not match '$re'"; exit 1; }
