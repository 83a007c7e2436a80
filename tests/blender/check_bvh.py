# Imports solve's BVH into Blender (background mode) as a user does (File > Import > Motion
# Capture (.bvh), Scale 0.01: the file is in centimetres) and checks the armature against the
# solve's own C3D of the same take: the bones, the frame count, and every joint's position in
# every frame (Blender's world is z up: Motive's (x, y, z) is Blender's (x, -z, y)).
#   blender -b --factory-startup --python check_bvh.py -- SOLVED.bvh SOLVED.c3d
# The solve's C3D is read with fingertrack's Python module (PYTHONPATH).
import sys

import bpy
import fingertrack
import numpy as np

bvh, c3d = sys.argv[sys.argv.index("--") + 1:][:2]
# Debian 12's Blender 3.4 runs on Python 3.11, whose open() refuses the mode 'rU' that its BVH
# importer passes ("ValueError: invalid mode: 'rU'"); Blender's own builds (Python 3.10) accept
# it. The importer's open() is given the mode without the 'U' (the same text mode).
import builtins
import io_anim_bvh.import_bvh as import_bvh
import_bvh.open = lambda path, mode="r", *a, **k: builtins.open(path, mode.replace("U", ""), *a, **k)
bpy.ops.import_anim.bvh(filepath=bvh, global_scale=0.01, axis_forward="-Z", axis_up="Y",
                        update_scene_fps=True, update_scene_duration=True)
arm = bpy.context.selected_objects[0]
assert arm.type == "ARMATURE", arm.type
names = set(b.name for b in arm.data.bones)
want = {"Hand"} | set(fingertrack.JOINT_NAMES)
missing = want - names
assert not missing, f"bones missing in Blender: {sorted(missing)}"
scene = bpy.context.scene
# The importer keys every BVH frame from frame_start on (it sets frame_end one past the last).
keys = {len(fc.keyframe_points) for fc in arm.animation_data.action.fcurves}
assert len(keys) == 1, f"curves with different key counts: {keys}"
frames = keys.pop()

take = fingertrack.read_take(c3d)
labels = list(take["names"])
pos = take["markers"]  # frames x markers x 3, metres
assert frames == pos.shape[0], f"Blender has {frames} frames, the solve {pos.shape[0]}"
rows = [labels.index(n) for n in fingertrack.JOINT_NAMES]
worst, total, count = 0.0, 0.0, 0
for f in range(frames):
    scene.frame_set(scene.frame_start + f)
    for j, name in enumerate(fingertrack.JOINT_NAMES):
        p = pos[f, rows[j]]
        if not np.all(np.isfinite(p)):
            continue  # a frame the solve left out (not initialised): the BVH holds the last pose
        head = arm.matrix_world @ arm.pose.bones[name].head
        motive = np.array([head.x, head.z, -head.y])
        d = float(np.linalg.norm(motive - p)) * 1000
        worst = max(worst, d)
        total += d
        count += 1
print(f"blender bvh: {len(names)} bones, {frames} frames, {count} joint positions: mean {total / count:.4f} mm, max {worst:.4f} mm")
assert count > 0.9 * frames * 20, f"only {count} joint positions compared"
assert worst <= 1.0, f"a joint is {worst:.3f} mm from the solve"
print("blender check passed")
