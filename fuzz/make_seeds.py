#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets into fuzz/corpus/<target>/.

Seeds: the dialect samples of crates/vsamesh/tests/data/ok, and tiny generated meshes
(tetrahedron, cube as triangles and as quads, octahedron, icosphere, two components, an open
grid, a cube with a fin, a soup with a duplicate and a flipped face) in every format and
encoding: OBJ, OFF, PLY (ASCII, binary little- and big-endian, one with triangle strips),
STL (ASCII, binary). The pipeline target's seeds are the same files behind two control bytes
(k and options, see fuzz/src/lib.rs). The meshes of data/ (100-400 KB) are not used: libFuzzer
would cut them to -max_len anyway, and small seeds mutate faster.

Usage: python3 fuzz/make_seeds.py   (from the repository root or anywhere)
"""
import math
import os
import shutil
import struct

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OK = os.path.join(ROOT, "crates", "vsamesh", "tests", "data", "ok")
OUT = os.path.join(ROOT, "fuzz", "corpus")


def tetra():
    v = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
    f = [(0, 2, 1), (0, 1, 3), (1, 2, 3), (0, 3, 2)]
    return v, f


def cube_quads():
    v = [(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)]
    f = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (1, 3, 7, 5), (3, 2, 6, 7), (2, 0, 4, 6)]
    return v, f


def triangulate(faces):
    return [(p[0], p[i], p[i + 1]) for p in faces for i in range(1, len(p) - 1)]


def cube():
    v, f = cube_quads()
    return v, triangulate(f)


def octahedron():
    v = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    f = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    return v, f


def icosphere():
    t = (1 + math.sqrt(5)) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    v = [tuple(c / math.sqrt(sum(x * x for x in p)) for c in p) for p in v]
    mid = {}
    out = []

    def m(a, b):
        key = (min(a, b), max(a, b))
        if key not in mid:
            p = [(x + y) / 2 for x, y in zip(v[a], v[b])]
            n = math.sqrt(sum(c * c for c in p))
            v.append(tuple(c / n for c in p))
            mid[key] = len(v) - 1
        return mid[key]

    for a, b, c in f:
        ab, bc, ca = m(a, b), m(b, c), m(c, a)
        out += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
    return v, out


def two_components():
    v, f = tetra()
    n = len(v)
    return v + [(x + 3, y, z) for x, y, z in v], f + [(a + n, b + n, c + n) for a, b, c in f]


def grid():
    n = 3
    v = [(x, y, 0) for y in range(n + 1) for x in range(n + 1)]
    f = []
    for y in range(n):
        for x in range(n):
            a = y * (n + 1) + x
            f += [(a, a + 1, a + n + 2), (a, a + n + 2, a + n + 1)]
    return v, f


def fin():
    v, f = cube()
    v = v + [(0.5, -1, 0.5)]
    return v, f + [(0, 1, len(v) - 1)]


def soup():
    v, f = cube()
    f = list(f)
    f.append(f[0])  # duplicate
    f[3] = (f[3][0], f[3][2], f[3][1])  # flipped
    v = v + [(5, 5, 5)]  # isolated vertex
    f.append((0, 0, 1))  # repeated index
    f.append((0, 1, 3))  # zero area? no: a real triangle over the cube's bottom
    return v, f


SHAPES = {
    "tetra": tetra,
    "cube": cube,
    "cubequads": cube_quads,
    "octa": octahedron,
    "ico": icosphere,
    "two": two_components,
    "grid": grid,
    "fin": fin,
    "soup": soup,
}


def fmt(x):
    return repr(float(x))


def obj(v, f):
    s = "# seed\n" + "".join(f"v {fmt(x)} {fmt(y)} {fmt(z)}\n" for x, y, z in v)
    return (s + "".join("f " + " ".join(str(i + 1) for i in p) + "\n" for p in f)).encode()


def off(v, f):
    s = f"OFF\n{len(v)} {len(f)} 0\n" + "".join(f"{fmt(x)} {fmt(y)} {fmt(z)}\n" for x, y, z in v)
    return (s + "".join(f"{len(p)} " + " ".join(map(str, p)) + "\n" for p in f)).encode()


def ply(v, f, enc):
    head = (f"ply\nformat {enc} 1.0\ncomment seed\nelement vertex {len(v)}\n"
            "property float x\nproperty float y\nproperty float z\n"
            f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n")
    if enc == "ascii":
        body = "".join(f"{fmt(x)} {fmt(y)} {fmt(z)}\n" for x, y, z in v)
        body += "".join(f"{len(p)} " + " ".join(map(str, p)) + "\n" for p in f)
        return (head + body).encode()
    e = "<" if enc == "binary_little_endian" else ">"
    body = b"".join(struct.pack(e + "3f", *p) for p in v)
    body += b"".join(struct.pack(e + "B" + f"{len(p)}i", len(p), *p) for p in f)
    return head.encode() + body


def ply_strips(v, f):
    # one strip per triangle pair is enough to exercise the strip decoder and its -1 restarts
    idx = []
    for a, b, c in f:
        idx += [a, b, c, -1]
    head = (f"ply\nformat ascii 1.0\nelement vertex {len(v)}\n"
            "property float x\nproperty float y\nproperty float z\n"
            "element tristrips 1\nproperty list int int vertex_indices\nend_header\n")
    body = "".join(f"{fmt(x)} {fmt(y)} {fmt(z)}\n" for x, y, z in v)
    return (head + body + f"{len(idx)} " + " ".join(map(str, idx)) + "\n").encode()


def normal(a, b, c):
    u = [b[i] - a[i] for i in range(3)]
    w = [c[i] - a[i] for i in range(3)]
    n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
    s = math.sqrt(sum(x * x for x in n)) or 1.0
    return tuple(x / s for x in n)


def stl_ascii(v, f):
    s = "solid seed\n"
    for t in triangulate(f):
        p = [v[i] for i in t]
        s += "facet normal " + " ".join(map(fmt, normal(*p))) + "\n outer loop\n"
        s += "".join("  vertex " + " ".join(map(fmt, q)) + "\n" for q in p)
        s += " endloop\nendfacet\n"
    return (s + "endsolid seed\n").encode()


def stl_binary(v, f):
    tris = triangulate(f)
    out = b"binary seed".ljust(80, b" ") + struct.pack("<I", len(tris))
    for t in tris:
        p = [v[i] for i in t]
        out += struct.pack("<12fH", *normal(*p), *p[0], *p[1], *p[2], 0)
    return out


def main():
    seeds = {"obj": [], "off": [], "ply": [], "stl": []}
    for name in sorted(os.listdir(OK)):
        ext = name.rsplit(".", 1)[-1].lower()
        if ext in seeds:
            with open(os.path.join(OK, name), "rb") as fh:
                seeds[ext].append((f"ok-{name}", fh.read()))
    for name, shape in SHAPES.items():
        v, f = shape()
        tris = triangulate(f)
        seeds["obj"].append((f"{name}.obj", obj(v, f)))
        seeds["off"].append((f"{name}.off", off(v, f)))
        for enc, tag in [("ascii", "a"), ("binary_little_endian", "le"), ("binary_big_endian", "be")]:
            seeds["ply"].append((f"{name}-{tag}.ply", ply(v, f, enc)))
        seeds["stl"].append((f"{name}-a.stl", stl_ascii(v, f)))
        seeds["stl"].append((f"{name}-b.stl", stl_binary(v, f)))
        if len(tris) <= 24:
            seeds["ply"].append((f"{name}-strips.ply", ply_strips(v, tris)))
    controls = [(5, 0x00), (0, 0x01), (7, 0x62), (11, 0x3C), (15, 0x54)]
    for target in ["obj", "off", "ply", "stl", "pipeline"]:
        d = os.path.join(OUT, target)
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
    for ext, files in seeds.items():
        for i, (name, data) in enumerate(files):
            with open(os.path.join(OUT, ext, f"seed-{name}"), "wb") as fh:
                fh.write(data)
            b0, b1 = controls[i % len(controls)]
            with open(os.path.join(OUT, "pipeline", f"seed-{name}"), "wb") as fh:
                fh.write(bytes([b0, b1]) + data)
    for target in ["obj", "off", "ply", "stl", "pipeline"]:
        print(target, len(os.listdir(os.path.join(OUT, target))), "seeds")


if __name__ == "__main__":
    main()
