#!/usr/bin/env python3
"""A lower bound on the charts any method needs under --max-elongation E (default 3.7 %).

Two faces whose normals are more than 2θ apart (θ = arccos(1 / (1 + E))) can share no cone of half angle θ, so a
set of face normals pairwise more than 2θ apart needs as many charts. This prints the largest such set that greedy
packings in 20 seeded orders find. Usage: scripts/chart_bound.py MESH.obj|MESH.stl [E_PERCENT]
"""
import math
import random
import struct
import sys


def triangles(path):
    """Triangles of an OBJ, an ASCII STL or a binary STL."""
    data = open(path, "rb").read()
    if path.lower().endswith(".obj"):
        vertices, out = [], []
        for line in data.decode("latin-1").splitlines():
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                vertices.append(tuple(map(float, parts[1:4])))
            elif parts[0] == "f":
                idx = [int(p.split("/")[0]) - 1 for p in parts[1:]]
                out += [(vertices[idx[0]], vertices[idx[k]], vertices[idx[k + 1]]) for k in range(1, len(idx) - 1)]
        return out
    if len(data) >= 84 and 84 + 50 * struct.unpack_from("<I", data, 80)[0] == len(data):
        count = struct.unpack_from("<I", data, 80)[0]
        return [tuple(struct.unpack_from("<3f", data, 84 + 50 * t + 12 + 12 * k) for k in range(3)) for t in range(count)]
    corners, out = [], []
    for line in data.decode("latin-1").splitlines():
        parts = line.split()
        if parts and parts[0] == "vertex":
            corners.append(tuple(map(float, parts[1:4])))
            if len(corners) == 3:
                out.append(tuple(corners))
                corners = []
    return out


def unit_normal(t):
    a, b, c = t
    u = [b[i] - a[i] for i in range(3)]
    w = [c[i] - a[i] for i in range(3)]
    n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
    length = math.sqrt(sum(x * x for x in n))
    return None if length == 0 else tuple(x / length for x in n)


def main():
    path = sys.argv[1]
    elongation = float(sys.argv[2]) / 100 if len(sys.argv) > 2 else 0.037
    theta = math.acos(1 / (1 + elongation))
    limit = math.cos(2 * theta)
    normals = [n for n in map(unit_normal, triangles(path)) if n]
    directions = sorted({tuple(round(x, 4) for x in n) for n in normals})
    rng = random.Random(1)
    best = 0
    for _ in range(20):
        rng.shuffle(directions)
        picked = []
        for n in directions:
            if all(n[0] * p[0] + n[1] * p[1] + n[2] * p[2] < limit for p in picked):
                picked.append(n)
        best = max(best, len(picked))
    print(f"{path}: {len(normals)} faces, {len(directions)} directions, half angle {math.degrees(theta):.2f} deg: "
          f"at least {best} charts")


if __name__ == "__main__":
    main()
