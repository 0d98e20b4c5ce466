# tools/cycles/compare.py - region means of hbig's and Cycles' images of
# units_scene.py's or glass_scene.py's scene, and their ratios (run by
# tools/compare_cycles.sh); the regions are regions.json's "keys" (floor and
# panel without them):
#
#   blender -b --factory-startup --python-exit-code 1 --python tools/cycles/compare.py -- OUT [TOLERANCE]
#
# Reads OUT/regions.json, OUT/cycles.exr and OUT/hbig.exr (written with
# --aov none); prints a table, writes OUT/compare.json, and fails (an
# exception: Blender exits 1) when a ratio is off 1 by more than TOLERANCE
# (default 0.03). Blender reads the EXRs (linear, as written).
import json
import os
import sys

import bpy
import numpy as np

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
out = os.path.abspath(argv[0] if argv else "cycles_units")
tolerance = float(argv[1]) if len(argv) > 1 else 0.03
regions = json.load(open(os.path.join(out, "regions.json")))


def pixels(name):
    """RGB, rows from the top, as float64."""
    img = bpy.data.images.load(os.path.join(out, name))
    img.colorspace_settings.name = "Non-Color"  # the file's numbers, unconverted
    w, h = img.size
    if w == 0 or h == 0:
        raise RuntimeError(name + ": Blender read no pixels (a multilayer EXR? render hbig with --aov none)")
    a = np.array(img.pixels[:], dtype=np.float64).reshape(h, w, img.channels)
    return a[::-1, :, :3]


def mean(img, box):
    x0, x1, y0, y1 = box
    return img[y0:y1, x0:x1].reshape(-1, 3).mean(axis=0)


def sem(img, box):
    """Standard error of the box's mean luminance-like sum (pixels as samples)."""
    x0, x1, y0, y1 = box
    v = img[y0:y1, x0:x1].sum(axis=2).ravel()
    return v.std(ddof=1) / np.sqrt(v.size) / max(v.mean(), 1e-30)


cycles, hbig = pixels("cycles.exr"), pixels("hbig.exr")
keys = regions.get("keys", ["floor", "panel"])
rows = {}
for key in keys:
    c, h = mean(cycles, regions[key]), mean(hbig, regions[key])
    rows[key] = {"box": regions[key], "cycles": c.tolist(), "hbig": h.tolist(), "ratio": (h.sum() / c.sum()),
                 "ratio_rgb": (h / np.maximum(c, 1e-30)).tolist(), "relative_se_cycles": sem(cycles, regions[key]),
                 "relative_se_hbig": sem(hbig, regions[key])}
closed = "floor_nadir_radiance" in regions
if closed:
    rows["floor_nadir_closed_form"] = regions["floor_nadir_radiance"]
    rows["panel_closed_form"] = regions["panel_radiance"]
json.dump(rows, open(os.path.join(out, "compare.json"), "w"), indent=1)
print("| region | Cycles (R, G, B) | hbig (R, G, B) | hbig / Cycles | relative s.e. (Cycles, hbig) |")
print("| --- | --- | --- | ---: | --- |")
for key in keys:
    r = rows[key]
    fmt = lambda v: "(" + ", ".join("%.4f" % x for x in v) + ")"
    print("| %s | %s | %s | %.4f | %.4f, %.4f |" % (key, fmt(r["cycles"]), fmt(r["hbig"]), r["ratio"], r["relative_se_cycles"],
                                              r["relative_se_hbig"]))
if closed:
    print("closed form: floor below the light %.4f, panel %s" % (regions["floor_nadir_radiance"], regions["panel_radiance"]))
bad = [k for k in keys if abs(rows[k]["ratio"] - 1.0) > tolerance]
if bad:
    raise RuntimeError("compare: hbig / Cycles off by more than %g for %s" % (tolerance, ", ".join(bad)))
print("compare: within %g" % tolerance)
