"""Import a `deixis generate` BVH into Blender the way docs/outputs.md describes, and say where it points.

Runs inside Blender (its own Python, bpy and the standard library only), headless or from the Text Editor:

    blender -b --factory-startup --python examples/blender_import_bvh.py -- g.bvh --target 2.0 -0.9 1.45

It imports at scale 1 with the importer's default axes (forward -Z, up Y), sets the scene to the file's
exact frame rate and to exactly its frames (Blender 3.4's importer puts the file's first frame on scene
frame 1 whatever Start Frame says, and only ever lengthens the scene), works around Debian's Blender 3.4 add-on
that opens files with mode 'rU' (gone in Python 3.11), and, with ``--target X Y Z`` (metres in the character's
frame, as given to `deixis generate`), places a red sphere there and prints the smallest eye-fingertip-target
angle and the time it comes. ``--json OUT`` writes the scene's rate and range and, per frame, the world
positions of the eye and fingertip bones' heads (what tests/test_blender_import.py compares with deixis).
"""

import argparse
import builtins
import json
import math
import sys

import bpy


def blender_from_ours(x, y, z):
    """Our frame (x forward, y left, z up) in Blender's after the import: the character faces -Y."""
    return (y, -x, z)


def import_bvh(path):
    """The armature, imported with the recipe's settings; the scene then spans exactly the file's frames."""
    opened = builtins.open

    def open_without_u(file, mode="r", *args, **kwargs):
        return opened(file, mode.replace("U", ""), *args, **kwargs)

    builtins.open = open_without_u  # only while the add-on reads the file
    try:
        bpy.ops.import_anim.bvh(filepath=path, global_scale=1.0, axis_forward="-Z", axis_up="Y",
                                update_scene_fps=True, update_scene_duration=True, frame_start=1)
    finally:
        builtins.open = opened
    armature = bpy.context.active_object
    first, last = armature.animation_data.action.frame_range
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = int(first), int(last)
    return armature


def bone_tracks(armature, names):
    """World positions of each named bone's head at every frame of the scene."""
    scene = bpy.context.scene
    tracks = {name: [] for name in names}
    for frame in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(frame)
        for name in names:
            tracks[name].append(list(armature.matrix_world @ armature.pose.bones[name].head))
    return tracks


def angle_deg(eye, tip, target):
    """deixis's pointing angle: between the ray eye -> fingertip and the direction fingertip -> target."""
    ray = [t - e for t, e in zip(tip, eye)]
    to_target = [g - t for g, t in zip(target, tip)]
    dot = sum(a * b for a, b in zip(ray, to_target))
    norms = math.sqrt(sum(a * a for a in ray)) * math.sqrt(sum(b * b for b in to_target))
    return math.degrees(math.acos(max(-1.0, min(1.0, dot / norms))))


def main(argv):
    parser = argparse.ArgumentParser(prog="blender_import_bvh.py")
    parser.add_argument("bvh")
    parser.add_argument("--target", type=float, nargs=3, metavar=("X", "Y", "Z"))
    parser.add_argument("--hand", choices=("right", "left"), default="right")
    parser.add_argument("--json", dest="json_out")
    args = parser.parse_args(argv)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    armature = import_bvh(args.bvh)
    scene = bpy.context.scene
    fps = scene.render.fps / scene.render.fps_base
    fingertip = f"{args.hand}_fingertip"
    tracks = bone_tracks(armature, ("eye", "right_fingertip", "left_fingertip"))
    print(f"{args.bvh}: frames {scene.frame_start}-{scene.frame_end} at {fps:g} fps "
          f"(file time t is frame {scene.frame_start} + t x {fps:g})")
    result = {"fps": fps, "frame_start": scene.frame_start, "frame_end": scene.frame_end, "tracks": tracks,
              "blender": bpy.app.version_string}
    if args.target:
        target = blender_from_ours(*args.target)
        bpy.ops.mesh.primitive_uv_sphere_add(radius=0.05, location=target)
        bpy.context.active_object.name = "target"
        angles = [angle_deg(e, t, target) for e, t in zip(tracks["eye"], tracks[fingertip])]
        best = min(range(len(angles)), key=angles.__getitem__)
        print(f"target at Blender {tuple(round(v, 3) for v in target)}: eye-fingertip angle {angles[best]:.2f} deg "
              f"at frame {scene.frame_start + best} (t = {best / fps:.3f} s)")
        result.update(target=list(target), angles_deg=angles)
    if args.json_out:
        with open(args.json_out, "w") as out:
            json.dump(result, out)


main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
