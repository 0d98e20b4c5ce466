# tools/cycles/glass_scene.py - issue 29's glass check against Cycles, the
# scene made, exported and rendered in Blender the way a user would (run by
# tools/compare_cycles.sh):
#
#   blender -b --factory-startup --python tools/cycles/glass_scene.py -- OUT [SPP] [BOUNCES]
#
# A smooth glass sphere (Principled BSDF: transmission 1, roughness 0, IOR
# 1.5, white) of radius 1 resting on a floor with a checker texture (8 x 8
# texels, closest filtering; roughness 0.5 and Specular 0, where Cycles'
# Principled diffuse is Lambert's for views near the normal), lit by a sun
# (2 W/m^2, 35 degrees from the zenith, angle 0: a delta, as glTF's) and a
# constant world (the environment hbig is given with --env-color), seen from
# straight above.
#
# The sphere gets a "glTF Material Output" node group with Thickness 1, the
# way Blender's glTF exporter is told the mesh bounds a volume: without it
# the file says thin-walled glass (KHR_materials_transmission alone), which
# does not refract, while Cycles' Principled glass always does.
#
# Writes OUT/glass.gltf (+ .bin, checker.png) with Blender's own exporter,
# OUT/cycles.exr (Cycles, CPU, SPP samples, BOUNCES bounces of every kind,
# caustics on, no clamping, no glossy filter, box filter, no denoising) and
# OUT/regions.json: pixel boxes of the floor in the sun, of the sun's shadow
# beside the sphere (lit by the world alone, partly through the glass) and of
# the sphere's middle (the floor seen refracted through it).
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
out = os.path.abspath(argv[0] if argv else "cycles_glass")
spp = int(argv[1]) if len(argv) > 1 else 128
bounces = int(argv[2]) if len(argv) > 2 else 8
os.makedirs(out, exist_ok=True)

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
W, H = 160, 120
WORLD = (0.3, 0.4, 0.5)
SUN_ZENITH = 35.0

# The checker: 8 x 8 texels of two colours, saved as a PNG beside the file.
N = 8
image = bpy.data.images.new("checker", N, N, alpha=False)
pixels = []
for y in range(N):
    for x in range(N):
        pixels += [0.8, 0.3, 0.15, 1.0] if (x + y) % 2 == 0 else [0.15, 0.45, 0.8, 1.0]
image.pixels = pixels
image.filepath_raw = os.path.join(out, "checker.png")
image.file_format = "PNG"
image.save()

bpy.ops.mesh.primitive_plane_add(size=8.0, location=(0.0, 0.0, 0.0))
floor = bpy.context.active_object
floor.name = "floor"
mat = bpy.data.materials.new("floor")
mat.use_nodes = True
p = mat.node_tree.nodes["Principled BSDF"]
p.inputs["Roughness"].default_value = 0.5
p.inputs["Specular"].default_value = 0.0
tex = mat.node_tree.nodes.new("ShaderNodeTexImage")
tex.image = image
tex.interpolation = "Closest"
mat.node_tree.links.new(tex.outputs["Color"], p.inputs["Base Color"])
floor.data.materials.append(mat)

bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, segments=96, ring_count=48, location=(0.0, 0.0, 1.0))
sphere = bpy.context.active_object
sphere.name = "glass"
bpy.ops.object.shade_smooth()
glass = bpy.data.materials.new("glass")
glass.use_nodes = True
g = glass.node_tree.nodes["Principled BSDF"]
g.inputs["Base Color"].default_value = (1.0, 1.0, 1.0, 1.0)
g.inputs["Roughness"].default_value = 0.0
g.inputs["Transmission"].default_value = 1.0
g.inputs["IOR"].default_value = 1.5
group = bpy.data.node_groups.new("glTF Material Output", "ShaderNodeTree")
group.inputs.new("NodeSocketFloat", "Thickness")
settings = glass.node_tree.nodes.new("ShaderNodeGroup")
settings.node_tree = group
settings.inputs["Thickness"].default_value = 1.0
sphere.data.materials.append(glass)

sun_data = bpy.data.lights.new("sun", type="SUN")
sun_data.energy = 2.0  # W/m^2
sun_data.angle = 0.0
sun = bpy.data.objects.new("sun", sun_data)
sun.location = (0.0, 0.0, 5.0)
sun.rotation_euler = (math.radians(SUN_ZENITH), 0.0, 0.0)  # shines down -Z, tilted towards +Y
scene.collection.objects.link(sun)

cam_data = bpy.data.cameras.new("top")
cam_data.sensor_fit = "VERTICAL"
cam_data.angle_y = math.radians(50.0)
cam = bpy.data.objects.new("top", cam_data)
cam.location = (0.0, 0.4, 7.0)  # looking down -Z
scene.collection.objects.link(cam)
scene.camera = cam

world = bpy.data.worlds.new("sky")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Color"].default_value = (*WORLD, 1.0)
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
scene.world = world

configure_cycles(scene, out, spp, bounces, W, H)

bpy.ops.export_scene.gltf(filepath=os.path.join(out, "glass.gltf"), export_format="GLTF_SEPARATE", export_lights=True,
                          export_cameras=True, export_apply=True)
bpy.ops.render.render(write_still=True)


def box(points):
    """Pixel box [x0, x1) x [y0, y1) (rows from the top) around world points."""
    xs, ys = [], []
    for q in points:
        v = world_to_camera_view(scene, cam, Vector(q))
        xs.append(v.x * W)
        ys.append((1.0 - v.y) * H)
    return [math.ceil(min(xs)), math.floor(max(xs)), math.ceil(min(ys)), math.floor(max(ys))]


# The sun shines towards -Y (tilted about X): the shadow falls on -Y of the
# sphere, its far part beyond the sphere's silhouette.
t = math.tan(math.radians(SUN_ZENITH))
regions = {
    "keys": ["floor", "shadow", "glass"],
    # The floor in the sun: three checker squares' worth, well away from the sphere.
    "floor": box([(1.8, -1.0, 0.0), (3.0, 1.8, 0.0)]),
    # The shadow's far end, beside the sphere (the shadow of its lower half).
    "shadow": box([(-0.25, -1.0 - 2.0 * t + 0.35, 0.0), (0.25, -1.15, 0.0)]),
    # The sphere's middle seen from above.
    "glass": box([(-0.3, -0.3, 2.0), (0.3, 0.3, 2.0)]),
    "world": list(WORLD),
    "sun_zenith_degrees": SUN_ZENITH,
}
with open(os.path.join(out, "regions.json"), "w") as f:
    json.dump(regions, f, indent=1)
print("glass_scene: wrote", out)
