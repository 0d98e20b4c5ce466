# tools/cycles/import_shot.py - does Blender's own glTF importer read and
# play a shot from `hbig scene animate`? (run by tools/compare_cycles.sh)
#
#   blender -b --factory-startup --python-exit-code 1 --python tools/cycles/import_shot.py -- SHOT.glb SECONDS
#
# Imports the file, checks that the animation came in (actions on the
# lights and the camera), and that at the shot's middle the lights and the
# camera have moved and at its end the lights are back where they started
# (the paths close). Raises (exit 1) otherwise.
import math
import sys

import bpy
import numpy

# Blender 3.4's importer still says np.bool, which Debian 12's numpy 1.24
# removed (Debian's pairing, not the file's doing).
if not hasattr(numpy, "bool"):
    numpy.bool = bool

argv = sys.argv[sys.argv.index("--") + 1:]
path, seconds = argv[0], float(argv[1])
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
scene = bpy.context.scene
fps = scene.render.fps / scene.render.fps_base
lights = [o for o in scene.objects if o.type == "LIGHT"]
cameras = [o for o in scene.objects if o.type == "CAMERA"]
animated = [o for o in lights + cameras if o.animation_data and o.animation_data.action]
if not lights or not cameras or len(animated) < len(lights):
    raise RuntimeError("import_shot: %d lights, %d cameras, %d animated" % (len(lights), len(cameras), len(animated)))


def state(frame):
    scene.frame_set(frame)
    return [tuple(o.matrix_world.translation) + tuple(o.matrix_world.to_quaternion()) for o in lights + cameras]


# Blender's importer puts time t at frame t x fps.
a, c = state(0), state(round(seconds * fps))
moved = [False] * len(a)
for part in (0.25, 0.33, 0.5):
    b = state(round(seconds * part * fps))
    moved = [m or max(abs(p - q) for p, q in zip(x, y)) > 1e-3 for m, x, y in zip(moved, a, b)]
closed = max(max(abs(p - q) for p, q in zip(x[:3], y[:3])) for x, y in zip(a[: len(lights)], c[: len(lights)]))
print("import_shot: %d lights and %d cameras imported, %d animated; %d moved during the shot; the lights' paths close within %.2g m"
      % (len(lights), len(cameras), len(animated), sum(moved), closed))
if sum(moved) < len(animated) or closed > 1e-3:
    raise RuntimeError("import_shot: the animation does not play as written")
