#!/usr/bin/env python3
"""Golden masks of PIL's polygon fill, as MapTracker draws pedestrian crossings
(cmap_utils/utils.py draw_polygons: ImageDraw.polygon(vertices, outline=1, fill=1)
on a 200 x 100 canvas), for tests/eval/cmap_raster_parity_test.cpp.

Run with Debian's Pillow 9.4:  /usr/bin/python3 tools/make_pil_polygon_masks.py
Writes tests/eval/data/pil_polygon_masks.json: [{"pts": [[x, y], ...] (canvas
pixels, float), "px": [y * 200 + x, ...] (the pixels PIL sets)}, ...].
"""
import json
import math
import pathlib
import random

import PIL
from PIL import Image, ImageDraw

W, H = 200, 100
rng = random.Random(7)
cases = []
for i in range(120):
    # A crossing 2-8 m by 2-6 m, rotated, somewhere in (and partly out of)
    # the 60 x 30 m range, as a closed ring of 5 vertices or resampled to 20.
    cx, cy = rng.uniform(-32, 32), rng.uniform(-17, 17)
    a, b = rng.uniform(1, 4), rng.uniform(1, 3)
    t = rng.uniform(0, math.pi)
    corners = []
    for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1)):
        x, y = sx * a, sy * b
        corners.append((cx + x * math.cos(t) - y * math.sin(t), cy + x * math.sin(t) + y * math.cos(t)))
    if i % 2:
        seg = [math.dist(corners[k], corners[k + 1]) for k in range(4)]
        total = sum(seg)
        pts = []
        for k in range(20):
            d = total * k / 19
            j = 0
            while j < 3 and d > seg[j]:
                d -= seg[j]
                j += 1
            f = min(1.0, d / seg[j])
            p0, p1 = corners[j], corners[j + 1]
            pts.append((p0[0] + (p1[0] - p0[0]) * f, p0[1] + (p1[1] - p0[1]) * f))
    else:
        pts = corners
    canvas = [((x + 30) / 60 * W, (y + 15) / 30 * H) for x, y in pts]
    mask = Image.new("L", size=(W, H), color=0)
    verts = list(canvas)
    if verts[0] != verts[-1]:
        verts.append(verts[0])
    ImageDraw.Draw(mask).polygon(verts, outline=1, fill=1)
    px = [y * W + x for y in range(H) for x in range(W) if mask.getpixel((x, y))]
    cases.append({"pts": [list(p) for p in canvas], "px": px})

out = pathlib.Path(__file__).resolve().parent.parent / "tests/eval/data/pil_polygon_masks.json"
out.write_text(json.dumps({"pillow": PIL.__version__, "width": W, "height": H, "cases": cases}) + "\n")
print("wrote", out, len(cases), "cases, Pillow", PIL.__version__)
