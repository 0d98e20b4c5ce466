# tools/cycles/cycles_setup.py - the Cycles settings the comparisons share
# (units_scene.py, glass_scene.py): CPU, SPP samples without adaptive
# sampling or denoising, BOUNCES bounces of every kind, no light threshold,
# no clamping and no glossy filter, a one-pixel box filter, the Standard view
# (linear numbers in a 32-bit EXR at OUT/cycles.exr), W x H pixels.
import os


def configure_cycles(scene, out, spp, bounces, width, height):
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = spp
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.max_bounces = bounces  # 0: direct light at the first hit, as hbig --max-depth 0
    c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = c.transparent_max_bounces = bounces
    c.volume_bounces = 0
    c.caustics_reflective = c.caustics_refractive = True
    c.blur_glossy = 0.0
    c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
    c.light_sampling_threshold = 0.0
    c.pixel_filter_type = "BOX"
    c.filter_width = 1.0
    c.seed = 1
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = os.path.join(out, "cycles.exr")
