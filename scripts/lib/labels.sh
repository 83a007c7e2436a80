# Shared by scripts/hard-cases and scripts/label-check (sourced, not run): the hard-case takes
# and the line solve prints about its labels.

# hard_case_side I: take I of the hard cases is a right hand when I is odd, a left one else.
hard_case_side() { [ $(($1 % 2)) -eq 1 ] && echo right || echo left; }

# hard_case_synth BIN I SECONDS LAYOUT OUT: take I of the hard cases (grasps only, seed 1000 + I),
# as a live5 or train20 capture; prints synth's summary.
hard_case_synth() {
  "$1" synth --layout "$4" --grasps 1 --seconds "$3" --seed $((1000 + $2)) --side "$(hard_case_side "$2")" -o "$5"
}

# parse_labels < solve's output: "ACCURACY OBSERVATIONS LONG_RUNS LONGEST_S" from its line
# "labels against the truth: ..." (nothing when it has none).
parse_labels() {
  sed -nE 's/labels against the truth: ([0-9.]+) % of ([0-9]+) .*, ([0-9]+) longer than 0.25 s, the longest ([0-9]+) frames \(([0-9.]+) s\).*/\1 \2 \3 \5/p'
}
