"""Generates the bundled example inputs of the README's workflows (deterministic):

- examples/sketch-R.png: the glyph "R" (examples/glyph-R/truth.json) drawn as a pencil-like
  sketch, 8-bit grey, with speckle noise (the image -> SVG workflow).
- examples/vase.ply: a 3D scan-like cloud of a vase (binary little-endian PLY, float32 x y z,
  12 000 points, 0.5 % noise; the 3D scan -> layered contours workflow).

Needs Pillow and numpy. Usage: python3 scripts/make_examples.py
"""

import json
import pathlib
import struct

import numpy as np
from PIL import Image, ImageDraw

ROOT = pathlib.Path(__file__).resolve().parent.parent
rng = np.random.default_rng(6)

# --- sketch-R.png
truth = json.loads((ROOT / "examples/glyph-R/truth.json").read_text())
size = 320
img = Image.new("L", (size, size), 235)
draw = ImageDraw.Draw(img)
for curve in truth["curves"]:
    pts = [(20 + p[0] * 280, size - (20 + p[1] * 280)) for p in curve["points"]]
    if curve["closed"]:
        pts.append(pts[0])
    for stroke in range(2):  # two wobbly pencil passes
        wobble = rng.normal(0, 0.8, (len(pts), 2))
        draw.line([(x + dx, y + dy) for (x, y), (dx, dy) in zip(pts, wobble)], fill=40, width=3)
a = np.asarray(img).astype(np.int16)
speckle = rng.random(a.shape) < 0.004
a[speckle] = 30
a += rng.normal(0, 6, a.shape).astype(np.int16)
Image.fromarray(np.clip(a, 0, 255).astype(np.uint8)).save(ROOT / "examples/sketch-R.png", optimize=True)

# --- vase.ply
n = 12000
z = rng.uniform(0, 10, n)
t = rng.uniform(0, 2 * np.pi, n)
r = 2 + 0.6 * np.sin(0.8 * z) + rng.normal(0, 0.05, n)
xyz = np.stack([r * np.cos(t), 0.8 * r * np.sin(t), z], axis=1).astype("<f4")
header = (
    "ply\nformat binary_little_endian 1.0\ncomment recurve example: a vase, 0.5 % noise\n"
    f"element vertex {n}\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
)
(ROOT / "examples/vase.ply").write_bytes(header.encode() + xyz.tobytes())
