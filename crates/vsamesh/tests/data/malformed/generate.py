#!/usr/bin/env python3
"""Writes the IO test corpus: valid dialect samples in ../ok and malformed files here.

Run from anywhere: `python3 crates/vsamesh/tests/data/malformed/generate.py`. The files are
committed; this script documents how each was made (binary ones especially) and regenerates
them. The expected error of every malformed file is in EXPECTED.tsv (variant and a fragment
of the location), checked by tests/io_malformed.rs.
"""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
OK = os.path.join(os.path.dirname(HERE), "ok")

CUBE_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
CUBE_Q = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
CUBE_T = [t for q in CUBE_Q for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))]


def write(folder, name, data):
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def ply_header(fmt, elements):
    lines = ["ply", f"format {fmt} 1.0", "comment vsamesh test corpus"]
    for name, count, props in elements:
        lines.append(f"element {name} {count}")
        lines += [f"property {p}" for p in props]
    lines.append("end_header")
    return ("\n".join(lines) + "\n").encode()


def cube_ply_le(faces=CUBE_Q):
    """Binary little-endian cube, float vertices, uchar/int lists."""
    head = ply_header(
        "binary_little_endian",
        [("vertex", 8, ["float x", "float y", "float z"]),
         ("face", len(faces), ["list uchar int vertex_indices"])],
    )
    body = b"".join(struct.pack("<3f", *v) for v in CUBE_V)
    body += b"".join(struct.pack("<B", len(f)) + struct.pack(f"<{len(f)}i", *f) for f in faces)
    return head + body


def stl_binary(tris, header=b"", count=None, verts=CUBE_V):
    header = header.ljust(80, b" ")[:80]
    n = len(tris) if count is None else count
    out = header + struct.pack("<I", n)
    for t in tris:
        out += struct.pack("<3f", 0, 0, 0)
        for v in t:
            out += struct.pack("<3f", *verts[v])
        out += b"\0\0"
    return out


def stl_ascii(tris, verts=CUBE_V):
    s = "solid cube\n"
    for t in tris:
        s += "  facet normal 0 0 0\n    outer loop\n"
        for v in t:
            s += "      vertex %r %r %r\n" % tuple(float(c) for c in verts[v])
        s += "    endloop\n  endfacet\n"
    return s + "endsolid cube\n"


def ok_samples():
    os.makedirs(OK, exist_ok=True)
    # big-endian, shuffled and extra vertex properties (a list among them), an extra element
    # between vertex and face, extra face properties before the list, ushort/uint list types
    head = ply_header(
        "binary_big_endian",
        [("vertex", 8, ["float nx", "double z", "uchar red", "list uchar float tex",
                        "float x", "short junk", "float y"]),
         ("material", 2, ["int id", "list int double params"]),
         ("face", 6, ["uchar flags", "list ushort uint vertex_indices", "float quality"])],
    )
    body = b""
    for i, (x, y, z) in enumerate(CUBE_V):
        body += struct.pack(">fdB", 0.5, z, 200) + struct.pack(">B2f", 2, 0.1, 0.2)
        body += struct.pack(">fhf", x, -7, y)
    for m in range(2):
        body += struct.pack(">ii", m, 3) + struct.pack(">3d", 1.0, 2.0, 3.0)
    for q in CUBE_Q:
        body += struct.pack(">BH4If", 1, 4, *q, 0.75)
    write(OK, "cube_big_endian_extras.ply", head + body)

    # triangle strips with -1 restarts: a 2x1 quad strip then a single triangle
    #   3---4---5
    #   | \ | \ |     strip 0 3 1 4 2 5 ; restart ; 0 1 3
    #   0---1---2
    grid = [(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 1, 0), (1, 1, 0), (2, 1, 0)]
    strip = [3, 0, 4, 1, 5, 2, -1, 0, 1, 3]
    head = ply_header(
        "binary_little_endian",
        [("vertex", 6, ["float x", "float y", "float z"]),
         ("tristrips", 1, ["list int int vertex_indices"])],
    )
    body = b"".join(struct.pack("<3f", *v) for v in grid)
    body += struct.pack("<i", len(strip)) + struct.pack(f"<{len(strip)}i", *strip)
    write(OK, "strips.ply", head + body)

    # ASCII with extra elements before and after, `vertex_index`, polygons, uint8/int16 types
    lines = [
        "ply", "format ascii 1.0", "comment extra elements everywhere", "obj_info made by hand",
        "element camera 1", "property float view_px", "property float view_py",
        "element vertex 5", "property float32 x", "property float32 y", "property float32 z",
        "property uint8 red",
        "element face 2", "property list uint8 int16 vertex_index", "property int proxy",
        "element edge 2", "property int vertex1", "property int vertex2",
        "end_header",
        "0.5 0.5",
        "0 0 0 255", "1 0 0 255", "1 1 0 255", "0 1 0 255", "0.5 0.5 1 0",
        "4 0 1 2 3 7", "3 0 1 4 2",
        "0 1", "1 2",
    ]
    write(OK, "extra_elements.ply", "\r\n".join(lines) + "\r\n")

    # COFF with comments, blank lines, a quad and a pentagon, vertex and face colours
    write(OK, "colored.off", """COFF
# a house: square base, roof point; colours after coordinates
5 2 0

0 0 0 255 0 0 255
1 0 0 0 255 0 255   # inline comment
1 1 0 0 0 255 255
0 1 0 255 255 0 255
0.5 1.5 0 0 0 0 255
4 0 1 2 3 1 0 0
5 0 1 2 4 3  0.5 0.5 0.5
""")
    write(OK, "normals_sameline.off",
          "NOFF 3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n")
    write(OK, "headerless.off", "3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")

    # OBJ with every corner form, negative indices, ignored records and a non-convex polygon
    write(OK, "dialect.obj", """# OBJ dialect sample
mtllib nothing.mtl
o thing
v 0 0 0
v 2 0 0
v 2 1 0
v 1 1 0 1.0
v 1 2 0 0.5 0.5 0.5
v 0 2 0
vt 0 0
vt 1 0
vn 0 0 1
g lshape
usemtl red
s off
# an L-shaped hexagon, non-convex at vertex 4 (1-based), starting where a fan would fold over
f 3//1 4 5/1 6//1 1/1/1 2/2/1
g tail
v 3 0 0
v 3 1 0
f -7 -2 -1 3/2
l 1 2
p 1
""")
    write(OK, "bom_crlf.obj", "\ufeffv 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n".encode())

    write(OK, "cube_ascii.stl", stl_ascii(CUBE_T))
    write(OK, "cube_solid_header.stl", stl_binary(CUBE_T, header=b"solid cube exported as binary"))


def malformed():
    rows = []

    def bad(name, data, variant, where=""):
        write(HERE, name, data)
        rows.append((name, variant, where))

    tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
    # OBJ
    bad("obj_bad_number.obj", tri + "v 1.0 abc 2\nf 1 2 3\n", "BadNumber", "line 4")
    bad("obj_bad_index.obj", tri + "f 1/1 x 3\n", "BadNumber", "line 4")
    bad("obj_nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "NonFinite", "line 2")
    bad("obj_index_zero.obj", tri + "f 0 1 2\n", "IndexOutOfRange", "line 4")
    bad("obj_index_out_of_range.obj", tri + "f 1 2 9\n", "IndexOutOfRange", "line 4")
    bad("obj_negative_too_far.obj", tri + "f -1 -2 -5\n", "IndexOutOfRange", "line 4")
    bad("obj_vertex_two_coords.obj", "v 0 0 0\nv 1 0\n", "CountMismatch", "line 2")
    bad("obj_empty.obj", "", "Empty")
    bad("obj_only_comments.obj", "# nothing\n\n# here\n", "Empty")
    bad("obj_degenerate_faces_only.obj", tri + "f 1 2\nf 3\n", "Empty")
    # OFF
    bad("off_empty.off", "", "Empty")
    bad("off_not_off.off", "HELLO 1 2\n", "Malformed", "line 1")
    bad("off_truncated.off", "OFF\n8 6 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n"
        "0 1 1\n4 0 3 2 1\n4 4 5 6 7\n", "Truncated", "line 12")
    bad("off_lying_header.off", "OFF\n4000000000 1 0\n0 0 0\n", "AbsurdCount", "line 2")
    bad("off_lying_small.off", "OFF\n1000000 2000000 0\n0 0 0\n", "Truncated", "line 2")
    bad("off_bad_count.off", "OFF\n3 x 0\n", "BadNumber", "line 2")
    bad("off_face_short.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "CountMismatch",
        "line 6")
    bad("off_index_out_of_range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
        "IndexOutOfRange", "face 0")
    bad("off_negative_index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n",
        "IndexOutOfRange", "line 6")
    bad("off_inf.off", "OFF\n3 1 0\n0 0 0\ninf 0 0\n0 1 0\n3 0 1 2\n", "NonFinite", "vertex 1")
    bad("off_trailing_data.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 2 1\n",
        "CountMismatch", "line 7")
    bad("off_4d.off", "4OFF\n3 1 0\n0 0 0 1\n1 0 0 1\n0 1 0 1\n3 0 1 2\n",
        "UnsupportedProperty", "line 1")
    # PLY
    good = cube_ply_le()
    bad("ply_truncated_binary.ply", good[: len(good) - 30], "Truncated", "face 4")
    bad("ply_lying_header_binary.ply",
        ply_header("binary_little_endian", [("vertex", 4000000000, ["float x", "float y",
                                                                     "float z"])])
        + struct.pack("<3f", 0, 0, 0), "AbsurdCount", "line 4")
    bad("ply_lying_header_small.ply",
        ply_header("binary_little_endian", [("vertex", 10000000, ["float x", "float y",
                                                                   "float z"]),
                                            ("face", 1, ["list uchar int vertex_indices"])])
        + struct.pack("<3f", 0, 0, 0), "Truncated", "line 4")
    bad("ply_lying_list.ply",
        ply_header("binary_little_endian", [("vertex", 3, ["float x", "float y", "float z"]),
                                            ("face", 1, ["list uint int vertex_indices"])])
        + struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<I3i", 4000000000, 0, 1, 2),
        "Truncated", "face 0")
    bad("ply_unsupported_type.ply", ply_header("ascii", [("vertex", 1, ["float128 x"])]),
        "UnsupportedProperty", "line 5")
    bad("ply_float_indices.ply",
        ply_header("ascii", [("vertex", 3, ["float x", "float y", "float z"]),
                             ("face", 1, ["list uchar float vertex_indices"])])
        + b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "UnsupportedProperty", "line 8")
    bad("ply_missing_z.ply", ply_header("ascii", [("vertex", 1, ["float x", "float y"])]) +
        b"0 0\n", "Malformed", "line 4")
    bad("ply_no_end_header.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n",
        "Truncated", "line 4")
    bad("ply_bad_magic.ply", "plx\nformat ascii 1.0\nend_header\n", "Malformed", "line 1")
    head = ply_header("ascii", [("vertex", 3, ["float x", "float y", "float z"]),
                                ("face", 1, ["list uchar int vertex_indices"])])
    bad("ply_ascii_bad_number.ply", head + b"0 0 0\n0.5 0.x 1\n0 1 0\n3 0 1 2\n", "BadNumber",
        "line 12")
    bad("ply_ascii_nan.ply", head + b"0 0 0\n1 0 0\n0 NaN 0\n3 0 1 2\n", "NonFinite",
        "vertex 2")
    bad("ply_ascii_index_out_of_range.ply", head + b"0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
        "IndexOutOfRange", "line 14")
    bad("ply_ascii_short_face.ply", head + b"0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "CountMismatch",
        "line 14")
    bad("ply_ascii_trailing.ply", head + b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 2 1\n",
        "CountMismatch", "line 15")
    bad("ply_ascii_truncated.ply", head + b"0 0 0\n1 0 0\n", "Truncated", "line 4")
    binhead = ply_header("binary_little_endian",
                         [("vertex", 3, ["float x", "float y", "float z"]),
                          ("face", 1, ["list uchar int vertex_indices"])])
    verts = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    bad("ply_binary_nan.ply", binhead + struct.pack("<9f", 0, 0, 0, 1, float("nan"), 0, 0, 1, 0)
        + struct.pack("<B3i", 3, 0, 1, 2), "NonFinite", "vertex 1")
    bad("ply_binary_negative_index.ply", binhead + verts + struct.pack("<B3i", 3, 0, -4, 2),
        "IndexOutOfRange", "face 0")
    bad("ply_binary_trailing.ply", binhead + verts + struct.pack("<B3i", 3, 0, 1, 2) + b"JUNK",
        "CountMismatch", "byte")
    striphead = ply_header("binary_little_endian",
                           [("vertex", 3, ["float x", "float y", "float z"]),
                            ("tristrips", 1, ["list int int vertex_indices"])])
    bad("ply_strip_bad_index.ply", striphead + verts + struct.pack("<i4i", 4, 0, 1, -2, 2),
        "IndexOutOfRange", "tristrips 0")
    bad("ply_no_faces.ply", ply_header("ascii", [("vertex", 3, ["float x", "float y",
                                                                "float z"]),
                                                 ("face", 0, ["list uchar int vertex_indices"])])
        + b"0 0 0\n1 0 0\n0 1 0\n", "Empty")
    bad("ply_empty.ply", "", "Empty")
    # STL
    cube = stl_binary(CUBE_T)
    bad("stl_truncated_binary.stl", cube[: 84 + 50 * 5 + 25], "Truncated", "triangle 5")
    bad("stl_lying_header.stl", stl_binary(CUBE_T[:1], count=0xFFFFFFFF), "AbsurdCount", "byte 80")
    bad("stl_binary_nan.stl", stl_binary(CUBE_T[:2], verts=[(0, 0, 0), (1, 0, 0),
                                                            (float("nan"), 1, 0), (0, 1, 0),
                                                            (0, 0, 1)] * 2),
        "NonFinite", "triangle 0")
    bad("stl_short.stl", b"\x01\x02" * 20, "Truncated", "byte 40")
    bad("stl_zero_triangles.stl", stl_binary([]), "Empty")
    bad("stl_empty.stl", "", "Empty")
    tri_stl = stl_ascii(CUBE_T[:2])
    bad("stl_ascii_truncated.stl", tri_stl[: tri_stl.index("endloop", 60)], "Truncated", "line")
    bad("stl_ascii_bad_number.stl", tri_stl.replace("vertex 1.0", "vertex 1.0.0", 1), "BadNumber",
        "facet 0")
    bad("stl_ascii_inf.stl", tri_stl.replace("vertex 1.0", "vertex -inf", 1), "NonFinite",
        "facet 0")
    lines = tri_stl.split("\n")
    four = "\n".join(lines[:5] + [lines[4]] + lines[5:])
    bad("stl_ascii_four_vertices.stl", four, "CountMismatch", "facet 0")
    bad("stl_ascii_bad_keyword.stl", tri_stl.replace("outer loop", "inner loop", 1), "Malformed",
        "line 3")
    # no extension the readers know, and content of no format
    bad("unknown_format.xyz", "hello world\n1 2 3\n", "UnknownFormat")

    with open(os.path.join(HERE, "EXPECTED.tsv"), "w") as f:
        f.write("file\tvariant\tlocation\n")
        for r in rows:
            f.write("\t".join(r) + "\n")


if __name__ == "__main__":
    ok_samples()
    malformed()
