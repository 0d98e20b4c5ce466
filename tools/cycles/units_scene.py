# tools/cycles/units_scene.py - issue 31's scene, made, exported and rendered
# in Blender the way a user would (run by tools/compare_cycles.sh):
#
#   blender -b --factory-startup --python tools/cycles/units_scene.py -- OUT [SPP] [point|spot|sun]
#
# A floor (Principled BSDF: base 0.5, roughness 1, Specular 0), one light
# (point: 100 W 2 m above the floor, radius 0, a true point; spot: the same
# pointing down, a 90-degree cone with blend 0.2, the floor below in its
# core; sun: 3 W/m^2, 30 degrees from the zenith, angle 0), a small emissive
# panel (Principled: base black, Specular 0, emission (1, 0.5, 0.25) at
# strength 5), a camera looking straight down (where Cycles' Principled
# diffuse is Lambert's: light and view both near the normal), no world
# light.
#
# Writes OUT/units.gltf (+ .bin) with Blender's own glTF exporter (lights in
# its default "Standard" mode: W to candela at 683 lm/W), OUT/cycles.exr
# (Cycles, CPU, direct light only, SPP samples, box filter, no denoising, no
# light threshold) and OUT/regions.json: pixel boxes of the floor under the
# light and of the panel, and the closed form of the floor's radiance.
import json
import math
import os
import sys

import bpy
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cycles_setup import configure_cycles  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
out = os.path.abspath(argv[0] if argv else "cycles_units")
spp = int(argv[1]) if len(argv) > 1 else 64
variant = argv[2] if len(argv) > 2 else "point"
assert variant in ("point", "spot", "sun"), variant
os.makedirs(out, exist_ok=True)

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
W, H = 160, 120


def principled(name, base, roughness, specular, emission=None, strength=0.0):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    p = mat.node_tree.nodes["Principled BSDF"]
    p.inputs["Base Color"].default_value = (*base, 1.0)
    p.inputs["Roughness"].default_value = roughness
    p.inputs["Specular"].default_value = specular
    if emission is not None:
        p.inputs["Emission"].default_value = (*emission, 1.0)
        p.inputs["Emission Strength"].default_value = strength
    return mat


bpy.ops.mesh.primitive_plane_add(size=8.0, location=(0.0, 0.0, 0.0))
floor = bpy.context.active_object
floor.name = "floor"
floor.data.materials.append(principled("floor", (0.5, 0.5, 0.5), 1.0, 0.0))

panel_centre = Vector((1.0, 0.55, 0.02))
bpy.ops.mesh.primitive_plane_add(size=0.4, location=panel_centre)
panel = bpy.context.active_object
panel.name = "panel"
panel.data.materials.append(principled("panel", (0.0, 0.0, 0.0), 0.5, 0.0, (1.0, 0.5, 0.25), 5.0))

lamp_data = bpy.data.lights.new("lamp", type=variant.upper())
if variant == "sun":
    lamp_data.energy = 3.0  # W/m^2
    lamp_data.angle = 0.0
else:
    lamp_data.energy = 100.0  # W
    lamp_data.shadow_soft_size = 0.0
if variant == "spot":
    lamp_data.spot_size = math.radians(90.0)
    lamp_data.spot_blend = 0.2
lamp = bpy.data.objects.new("lamp", lamp_data)
lamp.location = (0.0, 0.0, 2.0)  # every light of Blender's shines down its -Z
if variant == "sun":
    lamp.rotation_euler = (math.radians(30.0), 0.0, 0.0)
scene.collection.objects.link(lamp)

cam_data = bpy.data.cameras.new("top")
cam_data.sensor_fit = "VERTICAL"
cam_data.angle_y = math.radians(40.0)
cam = bpy.data.objects.new("top", cam_data)
cam.location = (0.5, 0.25, 5.0)  # looking down -Z
scene.collection.objects.link(cam)
scene.camera = cam

world = bpy.data.worlds.new("black")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
scene.world = world

configure_cycles(scene, out, spp, 0, W, H)

bpy.ops.export_scene.gltf(filepath=os.path.join(out, "units.gltf"), export_format="GLTF_SEPARATE", export_lights=True,
                          export_cameras=True, export_apply=True)
bpy.ops.render.render(write_still=True)


def box(lo, hi):
    """Pixel box [x0, x1) x [y0, y1) (rows from the top) of a world rectangle on the floor."""
    xs, ys = [], []
    for x in (lo[0], hi[0]):
        for y in (lo[1], hi[1]):
            v = world_to_camera_view(scene, cam, Vector((x, y, lo[2])))
            xs.append(v.x * W)
            ys.append((1.0 - v.y) * H)
    return [math.ceil(min(xs)), math.floor(max(xs)), math.ceil(min(ys)), math.floor(max(ys))]


# The floor under the light, away from the panel; the panel's inner part.
half = 0.12
regions = {
    "floor": box((-0.3, -0.3, 0.0), (0.3, 0.3, 0.0)),
    "panel": box(panel_centre - Vector((half, half, 0)), panel_centre + Vector((half, half, 0))),
}
# Closed form at the floor point below the light: L = rho / pi * I / d^2,
# I = P / (4 pi) (a spot is a masked point in Blender), or rho / pi * E cos.
regions["variant"] = variant
if variant == "sun":
    regions["floor_nadir_radiance"] = 0.5 / math.pi * 3.0 * math.cos(math.radians(30.0))
else:
    regions["floor_nadir_radiance"] = 0.5 / math.pi * 100.0 / (4.0 * math.pi) / 4.0
regions["panel_radiance"] = [5.0, 2.5, 1.25]
with open(os.path.join(out, "regions.json"), "w") as f:
    json.dump(regions, f, indent=1)
print("units_scene: wrote", out)
