#!/usr/bin/env python3
"""Writes colored_quads.gltf: two 1 x 1 quads side by side in XY facing +Z (left x in [-1, 0],
right x in [0, 1], y in [-0.5, 0.5]), each with one COLOR_0 and one TEXCOORD_1 value on all
four corners, so every pixel of a quad shows exactly that value (no interpolation between
different values). Left: colour (1, 0, 0, 1), UV1 (1, 0). Right: colour (0.2, 0.6, 1, 1),
UV1 (0.5, 0.25). TEXCOORD_0 spans each quad 0..1. Run it from this folder."""
import base64
import json
import struct

quads = [
    (-1.0, (1.0, 0.0, 0.0, 1.0), (1.0, 0.0)),
    (0.0, (0.2, 0.6, 1.0, 1.0), (0.5, 0.25)),
]
positions, normals, uv0, uv1, colors, indices = [], [], [], [], [], []
for left, color, second_uv in quads:
    base = len(positions)
    # Top-left, top-right, bottom-right, bottom-left (uv (0, 0) at the top-left).
    for u, v in [(0, 0), (1, 0), (1, 1), (0, 1)]:
        positions.append((left + u, 0.5 - v, 0.0))
        normals.append((0.0, 0.0, 1.0))
        uv0.append((float(u), float(v)))
        uv1.append(second_uv)
        colors.append(color)
    # Counter-clockwise seen from +Z.
    indices += [base, base + 3, base + 2, base, base + 2, base + 1]

def pack(fmt, rows):
    return b"".join(struct.pack("<" + fmt, *r) for r in rows)

views = [
    (pack("3f", positions), "VEC3"),
    (pack("3f", normals), "VEC3"),
    (pack("2f", uv0), "VEC2"),
    (pack("2f", uv1), "VEC2"),
    (pack("4f", colors), "VEC4"),
]
blob = b""
buffer_views, accessors = [], []
for data, kind in views:
    buffer_views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)})
    accessors.append({"bufferView": len(buffer_views) - 1, "componentType": 5126,
                      "count": len(positions), "type": kind})
    blob += data
accessors[0]["min"] = [min(p[i] for p in positions) for i in range(3)]
accessors[0]["max"] = [max(p[i] for p in positions) for i in range(3)]
index_data = struct.pack("<%dH" % len(indices), *indices)
buffer_views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(index_data)})
accessors.append({"bufferView": len(buffer_views) - 1, "componentType": 5123,
                  "count": len(indices), "type": "SCALAR"})
blob += index_data

gltf = {
    "asset": {"version": "2.0", "generator": "make_colored_quads.py"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [{"name": "ColoredQuads", "mesh": 0}],
    "meshes": [{"name": "ColoredQuads", "primitives": [{
        "attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2, "TEXCOORD_1": 3, "COLOR_0": 4},
        "indices": 5,
    }]}],
    "buffers": [{"byteLength": len(blob),
                 "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
    "bufferViews": buffer_views,
    "accessors": accessors,
}
with open("colored_quads.gltf", "w") as f:
    json.dump(gltf, f, indent=1)
    f.write("\n")
