#!/usr/bin/env python3
"""Regenerates tests/data/ (small valid meshes) and tests/data/malformed/ (the hostile
corpus) for the io/validate tests. Deterministic: running it twice gives the same bytes.
Everything here is generated, so it is CC0 / public domain.

    python3 tools/gen_io_fixtures.py
"""
import base64
import json
import math
import os
import struct

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data")
BAD = os.path.join(ROOT, "malformed")

CUBE_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
# outward, counter-clockwise
CUBE_Q = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
CUBE_EDGES = [(0, 1), (1, 2), (2, 6)]


def write(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    mode = "wb" if isinstance(data, (bytes, bytearray)) else "w"
    with open(path, mode, newline="" if mode == "w" else None) as f:
        f.write(data)


def cube_obj():
    out = ["# unit cube: groups, materials, texture coordinates, normals,",
           "# every face-corner syntax and relative indices",
           "mtllib cube.mtl", "o cube"]
    out += ["v %g %g %g" % v for v in CUBE_V]
    out += ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1", "vn 0 0 -1", "vn 0 0 1"]
    out += ["g bottom", "usemtl grey", "s off", "f 1/1/1 4/4/1 3/3/1 2/2/1",
            "g top", "f -4/1/2 -3/2/2 -2/3/2 -1/4/2",  # 5 6 7 8 relative to 8 vertices
            "g sides", "s 1", "f 1//1 2//1 6//1 5//1", "f 2/1 3/2 7/3 6/4",
            "f 3 4 8 7", "f 4 1 5 8 # trailing comment",
            "l 1 2 3", "l 3/1 7/2", "p 1"]
    return "\n".join(out) + "\n"


def mixed_obj():
    # a pentagon, a quad and a triangle in the plane z = 0 (like spot_control's mix)
    v = [(0, 0, 0), (2, 0, 0), (2, 1, 0), (1, 1.5, 0), (0, 1, 0), (3, 0, 0), (3, 1, 0), (2.5, 2, 0)]
    out = ["v %g %g %g" % p for p in v]
    out += ["vn 0 0 1", "f 1//1 2//1 3//1 4//1 5//1", "f 2//1 6//1 7//1 3//1", "f 3//1 7//1 8//1"]
    return "\r\n".join(out) + "\r\n"


def torus(n=8, m=6, big=2.0, small=0.6):
    v = []
    for i in range(n):
        for j in range(m):
            u, w = 2 * math.pi * i / n, 2 * math.pi * j / m
            r = big + small * math.cos(w)
            v.append((round(r * math.cos(u), 6), round(r * math.sin(u), 6), round(small * math.sin(w), 6)))
    q = []
    for i in range(n):
        for j in range(m):
            a, b = i * m + j, ((i + 1) % n) * m + j
            c, d = ((i + 1) % n) * m + (j + 1) % m, i * m + (j + 1) % m
            q.append((a, b, c, d))
    return v, q


def torus_obj():
    v, q = torus()
    out = ["# quad torus, genus 1"] + ["v %r %r %r" % p for p in v]
    out += ["f %d %d %d %d" % tuple(x + 1 for x in f) for f in q]
    return "\n".join(out) + "\n"


def cube_off():
    out = ["COFF", "# unit cube with vertex and face colours", "8 6 12"]
    out += ["%g %g %g 255 128 0 255" % p for p in CUBE_V]
    out += ["4 %d %d %d %d 0.5 0.5 0.5 1" % f for f in CUBE_Q]
    return "\n".join(out) + "\n"


# PLY cube: float x y z, float nx ny nz, uchar quality, a skipped vertex list,
# face: int flags + vertex_indices (uchar int) + texcoord list; a material element with a
# list property; an edge element.
PLY_HEAD = """ply
format {fmt} 1.0
comment unit cube, extra properties, other elements, explicit edges
element vertex 8
property float x
property float y
property float z
property float nx
property float ny
property float nz
property uchar quality
property list uchar float extra
element material 1
property list int float colour
property float shine
element face 6
property int flags
property list uchar int vertex_indices
property list uchar float texcoord
element edge 3
property int vertex1
property int vertex2
property uchar crease
end_header
"""


def normal(p):
    x, y, z = (c - 0.5 for c in p)
    s = math.sqrt(x * x + y * y + z * z)
    return (x / s, y / s, z / s)


def cube_ply_ascii():
    out = PLY_HEAD.format(fmt="ascii")
    for i, p in enumerate(CUBE_V):
        n = normal(p)
        extra = "2 0.25 0.75" if i % 2 == 0 else "0"
        out += "%g %g %g %r %r %r %d %s\n" % (p + tuple(float(struct.unpack("<f", struct.pack("<f", c))[0]) for c in n) + (i * 10, extra))
    out += "3 1 0.5 0.25 2.5\n"
    for i, f in enumerate(CUBE_Q):
        out += "%d 4 %d %d %d %d 2 0 1\n" % ((i,) + f)
    for a, b in CUBE_EDGES:
        out += "%d %d 1\n" % (a, b)
    return out


def cube_ply_binary(big):
    e = ">" if big else "<"
    out = bytearray(PLY_HEAD.format(fmt="binary_big_endian" if big else "binary_little_endian").encode())
    for i, p in enumerate(CUBE_V):
        out += struct.pack(e + "6fB", *(p + normal(p) + (i * 10,)))
        if i % 2 == 0:
            out += struct.pack(e + "B2f", 2, 0.25, 0.75)
        else:
            out += struct.pack(e + "B", 0)
    out += struct.pack(e + "i3ff", 3, 1, 0.5, 0.25, 2.5)
    for i, f in enumerate(CUBE_Q):
        out += struct.pack(e + "iB4iB2f", i, 4, *f, 2, 0.0, 1.0)
    for a, b in CUBE_EDGES:
        out += struct.pack(e + "iiB", a, b, 1)
    return bytes(out)


def gltf_doc(buffer_uri=None, bin_len=None):
    """Two nodes instancing one mesh (a square as two indexed triangles plus a
    non-indexed triangle and a LINES primitive that is skipped), and a second mesh drawn
    as a triangle strip under a mirroring node (negative determinant)."""
    pos = struct.pack("<12f", 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0)
    idx = struct.pack("<6H", 0, 1, 2, 0, 2, 3)
    tri = struct.pack("<9f", 0, 0, 1, 1, 0, 1, 0, 1, 1)
    strip = struct.pack("<12f", 0, 0, 2, 1, 0, 2, 0, 1, 2, 1, 1, 2)
    blob = pos + idx + b"\0" * 4 + tri + strip
    views = [
        {"buffer": 0, "byteOffset": 0, "byteLength": 48},
        {"buffer": 0, "byteOffset": 48, "byteLength": 12},
        {"buffer": 0, "byteOffset": 64, "byteLength": 36},
        {"buffer": 0, "byteOffset": 100, "byteLength": 48},
    ]
    acc = [
        {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
        {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"},
        {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 1], "max": [1, 1, 1]},
        {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 2], "max": [1, 1, 2]},
    ]
    meshes = [
        {"primitives": [
            {"attributes": {"POSITION": 0}, "indices": 1},
            {"attributes": {"POSITION": 2}},
            {"attributes": {"POSITION": 0}, "mode": 1},
        ]},
        {"primitives": [{"attributes": {"POSITION": 3}, "mode": 5}]},
    ]
    nodes = [
        {"children": [1, 2]},
        {"mesh": 0, "translation": [10, 0, 0]},
        {"mesh": 0, "rotation": [0, 0, 0.7071067811865476, 0.7071067811865476], "scale": [2, 2, 2]},
        {"mesh": 1, "matrix": [-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]},
    ]
    doc = {
        "asset": {"version": "2.0", "generator": "quadlod tools/gen_io_fixtures.py"},
        "scene": 0,
        "scenes": [{"nodes": [0, 3]}, {"name": "not the default scene"}],
        "nodes": nodes,
        "meshes": meshes,
        "accessors": acc,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob)}],
    }
    if buffer_uri is not None:
        doc["buffers"][0]["uri"] = buffer_uri(blob)
    return doc, blob


def gltf_embedded():
    doc, _ = gltf_doc(lambda b: "data:application/octet-stream;base64," + base64.b64encode(b).decode())
    return json.dumps(doc, indent=1, sort_keys=True) + "\n"


def glb(doc, blob):
    j = json.dumps(doc, separators=(",", ":"), sort_keys=True).encode()
    j += b" " * ((4 - len(j) % 4) % 4)
    b = blob + b"\0" * ((4 - len(blob) % 4) % 4)
    body = struct.pack("<II", len(j), 0x4E4F534A) + j + struct.pack("<II", len(b), 0x004E4942) + b
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def scene_glb():
    doc, blob = gltf_doc()
    return glb(doc, blob)


def moebius_obj(n=8):
    out = ["# a Moebius strip of quads: not orientable"]
    for i in range(n):
        u = 2 * math.pi * i / n
        for w in (1, -1):
            r = 1 + 0.5 * w * math.cos(u / 2)
            out.append("v %r %r %r" % (round(r * math.cos(u), 6), round(r * math.sin(u), 6), round(0.5 * w * math.sin(u / 2), 6)))
    top, bot = (lambda i: 2 * i + 1), (lambda i: 2 * i + 2)
    for i in range(n - 1):
        out.append("f %d %d %d %d" % (top(i), bot(i), bot(i + 1), top(i + 1)))
    out.append("f %d %d %d %d" % (top(n - 1), bot(n - 1), top(0), bot(0)))
    return "\n".join(out) + "\n"


def main():
    write(os.path.join(ROOT, "cube.obj"), cube_obj())
    write(os.path.join(ROOT, "mixed.obj"), mixed_obj())
    write(os.path.join(ROOT, "torus.obj"), torus_obj())
    write(os.path.join(ROOT, "cube.off"), cube_off())
    write(os.path.join(ROOT, "cube_ascii.ply"), cube_ply_ascii())
    write(os.path.join(ROOT, "cube_le.ply"), cube_ply_binary(False))
    write(os.path.join(ROOT, "cube_be.ply"), cube_ply_binary(True))
    write(os.path.join(ROOT, "scene.gltf"), gltf_embedded())
    write(os.path.join(ROOT, "scene.glb"), scene_glb())
    # non-manifold and bowtie inputs that repairs fix
    write(os.path.join(ROOT, "fin.obj"), "v 0 0 0\nv 1 0 0\nv 0.5 1 0\nv 0.5 -1 0\nv 0.5 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n")
    write(os.path.join(ROOT, "bowtie.off"), "OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n-1 0 0\n-1 -1 0\n3 0 1 2\n3 0 3 4\n")

    # ---- malformed corpus: each file fails to read, or fails validation as noted in
    # tests/io.rs (the table there is the specification of the expected error kinds)
    bad = lambda name, data: write(os.path.join(BAD, name), data)
    ascii_ply = cube_ply_ascii()
    le_ply = cube_ply_binary(False)
    bad("truncated_vertex.obj", "v 0 0 0\nv 1 0 0\nv 1 1")
    bad("nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n")
    bad("inf.obj", "v 0 0 0\nv 1 0 0\nv 0 1e999 0\nf 1 2 3\n")
    bad("index_out_of_range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")
    bad("index_zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")
    bad("negative_past_start.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n")
    bad("bad_number.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 three\n")
    bad("empty.obj", "")
    bad("only_comments.obj", "# nothing here\n\n")
    bad("moebius.obj", moebius_obj())
    bad("nonmanifold.obj", open(os.path.join(ROOT, "fin.obj")).read())
    bad("degenerate.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 4\nf 1 2 3\n")
    bad("binary_garbage.obj", bytes(range(256)) * 4)
    bad("truncated_le.ply", le_ply[: len(le_ply) - 7])
    bad("truncated_header.ply", ascii_ply[:120])
    bad("bad_magic.ply", "plx\n" + ascii_ply[4:])
    bad("missing_format.ply", ascii_ply.replace("format ascii 1.0\n", ""))
    bad("unsupported_format.ply", ascii_ply.replace("format ascii 1.0", "format binary_middle_endian 1.0"))
    bad("unsupported_type.ply", ascii_ply.replace("property float x", "property int128 x"))
    bad("nan.ply", le_ply[: le_ply.index(b"end_header\n") + 11] + struct.pack("<f", float("nan")) + le_ply[le_ply.index(b"end_header\n") + 15:])
    bad("index_out_of_range.ply", ascii_ply.replace("0 4 0 3 2 1 2 0 1", "0 4 0 3 2 8 2 0 1"))
    bad("negative_index.ply", ascii_ply.replace("0 4 0 3 2 1 2 0 1", "0 4 0 3 -2 1 2 0 1"))
    bad("count_too_small.ply", ascii_ply.replace("element face 6", "element face 5"))
    bad("count_too_large.ply", le_ply.replace(b"element face 6", b"element face 7"))
    bad("huge_vertex_count.ply", le_ply.replace(b"element vertex 8", b"element vertex 18446744073709551615"))
    head = (PLY_HEAD.format(fmt="binary_little_endian").replace("element vertex 8", "element vertex 0")
            .replace("element material 1", "element material 0").replace("element face 6", "element face 1")
            .replace("property list uchar int vertex_indices", "property list uint int vertex_indices"))
    bad("huge_list_count.ply", head.encode() + struct.pack("<iI", 0, 0xFFFFFFFF) + b"\0" * 16)
    bad("empty_header_only.ply", "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n")
    bad("bad_uchar.ply", ascii_ply.replace("\n0 4 0 3 2 1", "\n0 400 0 3 2 1"))
    bad("off_binary.off", b"OFF BINARY\n" + struct.pack(">3i", 3, 1, 0) + b"\0" * 64)
    bad("bad_magic.off", "OFX\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    bad("truncated.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 # cut here\n")
    bad("counts_past_end.off", "OFF\n8 6 12\n0 0 0\n1 0 0\n1 1 0\n")
    bad("huge_count.off", "OFF\n99999999999999 1 0\n0 0 0\n")
    bad("index_out_of_range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n")
    bad("nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n")
    bad("trailing.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n")
    bad("empty.off", "OFF\n0 0 0\n")
    bad("bowtie_strict.off", open(os.path.join(ROOT, "bowtie.off")).read())
    doc, blob = gltf_doc(lambda b: "data:application/octet-stream;base64," + base64.b64encode(b).decode())
    d = json.loads(json.dumps(doc))
    d["accessors"][1]["count"] = 7  # 14 bytes > the 12-byte view
    bad("oob_accessor.gltf", json.dumps(d, sort_keys=True))
    d = json.loads(json.dumps(doc))
    d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 99
    bad("bad_position_accessor.gltf", json.dumps(d, sort_keys=True))
    d = json.loads(json.dumps(doc))
    d["nodes"][1]["children"] = [0]
    bad("node_cycle.gltf", json.dumps(d, sort_keys=True))
    d = json.loads(json.dumps(doc))
    d["buffers"][0]["uri"] = "data:application/octet-stream;base64,@@@@"
    bad("bad_base64.gltf", json.dumps(d, sort_keys=True))
    d = json.loads(json.dumps(doc))
    d["buffers"][0]["uri"] = "missing%FF.bin"
    bad("bad_uri.gltf", json.dumps(d, sort_keys=True))
    d = json.loads(json.dumps(doc))
    d["extensionsRequired"] = ["KHR_draco_mesh_compression"]
    d["extensionsUsed"] = ["KHR_draco_mesh_compression"]
    bad("draco_required.gltf", json.dumps(d, sort_keys=True))
    bad("not_json.gltf", "{\"asset\": ")
    g = scene_glb()
    bad("truncated.glb", g[: len(g) - 20])
    bad("bad_version.glb", g[:4] + struct.pack("<I", 3) + g[8:])
    bad("short_length.glb", g[:8] + struct.pack("<I", 4) + g[12:])
    # a bad index in the BIN chunk: 7 in a 4-vertex primitive
    d2, blob2 = gltf_doc()
    blob2 = blob2[:48] + struct.pack("<H", 7) + blob2[50:]
    bad("bad_index.glb", glb(d2, blob2))


if __name__ == "__main__":
    main()
