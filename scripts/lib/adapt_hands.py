"""The simulated hands and takes that scripts/adapt-check and scripts/adapt-graft measure `adapt` on
(imported, not run): hand i of the whole population (--hand-seed 5000 + i, right and left in
turn), a 30-s live5 take to adapt on (--seed 100 + i) and another motion to test on
(--seed 200 + i), as its live5 capture and its 20-marker one."""


def hand_side(i):
    """Hand i is a right hand when i is odd, a left one else."""
    return "right" if i % 2 else "left"


def synth_take(run, i, kind, path, extra=()):
    """Makes take `kind` (adapt: live5 to adapt on; test: live5 of another motion; test20: the same
    motion, 20 markers; flat: 3 s of the flat hand, no occlusions or ghosts, for `calibrate`) of
    hand i at path, with `run(*fingertrack_args)`."""
    layout, seed, seconds, own = {"adapt": ("live5", 100 + i, 30, []), "test": ("live5", 200 + i, 30, []),
                                  "test20": ("train20", 200 + i, 30, []),
                                  "flat": ("live5", 300 + i, 3, ["--pose", "flat", "--occlusion", "0", "--ghosts", "0"])}[kind]
    run("synth", "--layout", layout, "--seconds", str(seconds), "--seed", str(seed), "--hand-seed", str(5000 + i),
        "--side", hand_side(i), *extra, *own, "-o", path)
