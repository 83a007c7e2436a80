"""Track a hand from a recorded take in Python, notebook-sized.

    PYTHONPATH=build/release/python python3 examples/track_python.py TAKE [--side left|right] [-o joints.npy]

TAKE: a live5 take (C3D, Motive CSV, Qualisys TSV) with the five fingertip markers unlabelled and
the hand's rigid body (e.g. from `fingertrack synth --layout live5 -o take.c3d`). Prints how often
each finger had its marker and the mean flexion of each finger's middle joint; writes the joints
(frames x 20 x 3, metres, world, rows in fingertrack.JOINT_NAMES order) with -o.
"""
import argparse

import numpy as np

import fingertrack as ft


def angle(a, b, c):
    """The angle at b (degrees) between b->a and b->c, per frame."""
    u, v = a - b, c - b
    cos = np.sum(u * v, axis=-1) / (np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1))
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("take")
    ap.add_argument("--side", default="right", choices=["left", "right"])
    ap.add_argument("--rigid-body", default="Hand")
    ap.add_argument("-o", "--output")
    a = ap.parse_args()

    take = ft.read_take(a.take, rigid_body=a.rigid_body)
    body = take["rigid_bodies"][a.rigid_body]
    unlabelled = ~take["labelled"]
    tracker = ft.Tracker(side=a.side)
    out = tracker.solve(take["markers"][:, unlabelled], body["pos"], body["quat_xyzw"], take["times"], body["valid"])
    joints = out["joints"]
    print(f"{take['frames']} frames at {take['rate']:g} Hz, {a.side} hand")

    seen = np.mean(out["marker_of_finger"] >= 0, axis=0)
    fingers = ["Thumb", "Index", "Middle", "Ring", "Pinky"]
    print("fingertip from a marker: " + ", ".join(f"{f} {100 * s:.1f} %" for f, s in zip(fingers, seen)))

    name = {n: i for i, n in enumerate(ft.JOINT_NAMES)}
    ok = (out["flags"] & (1 << ft.FLAG_NAMES.index("not_initialised"))) == 0
    for f in fingers[1:]:
        pip = angle(joints[:, name[f + "_MCP"]], joints[:, name[f + "_PIP"]], joints[:, name[f + "_DIP"]])
        print(f"{f:6s} PIP angle: mean {np.mean(pip[ok]):.1f} deg, range {np.min(pip[ok]):.1f}-{np.max(pip[ok]):.1f} deg")
    if a.output:
        np.save(a.output, joints)
        print(f"joints written to {a.output} ({joints.shape})")


if __name__ == "__main__":
    main()
