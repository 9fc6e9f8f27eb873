#!/usr/bin/env python3
"""How much of a mesh's crease length *any* quad mesh of N quads can cover, if its edges along
the creases are about c * mu long (mu = sqrt(area / N)).

Usage: tools/crease_chord_bound.py MESH N [--angle DEG] [--tol T] [--lengths 0.75,1,1.25]

Feature fidelity (issue 6; `quadlod stats --crease-angle`, the evaluator's creases.py) counts a
crease point as covered when it is within T * mu (default 0.02) of a mesh edge. An edge along
a curved crease is a chord: it departs from the crease by up to its sagitta, about
l^2 / (8 R) for a chord of length l on a crease of radius R, and only the part of the chord
where the departure is below T * mu counts. For each crease edge of MESH (dihedral angle above
DEG, in chains between junctions) this measures the departure of the chord of length l
centred on it from the crease, and credits the covered fraction of a parabolic sagitta
profile, 1 - sqrt(1 - T * mu / s) when s > T * mu. The result is an upper bound on the
coverage of a mesh whose crease edges have length l: it assumes every edge lies on the
crease with both ends exactly on it, and every part of the crease is followed.
Pure Python (no dependencies).
"""
import argparse, math, os, sys
from collections import defaultdict



def read_tris(path):
    ext = os.path.splitext(path)[1].lower()
    v, f = [], []
    with open(path) as fh:
        if ext == ".obj":
            for line in fh:
                s = line.split()
                if s and s[0] == "v":
                    v.append(tuple(map(float, s[1:4])))
                elif s and s[0] == "f":
                    f.append([int(x.split("/")[0]) - 1 for x in s[1:]])
        elif ext == ".off":
            toks = fh.read().split()
            assert toks[0] == "OFF", "not an OFF file"
            nv, nf = int(toks[1]), int(toks[2])
            k = 4
            for _ in range(nv):
                v.append(tuple(map(float, toks[k:k + 3])))
                k += 3
            for _ in range(nf):
                n = int(toks[k])
                f.append([int(x) for x in toks[k + 1:k + 1 + n]])
                k += 1 + n
        else:
            sys.exit("only .obj and .off inputs")
    tris = []
    for p in f:  # fan-triangulate polygons
        tris.extend([p[0], p[i], p[i + 1]] for i in range(1, len(p) - 1))
    return v, tris


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mesh")
    ap.add_argument("quads", type=int)
    ap.add_argument("--angle", type=float, default=60.0)
    ap.add_argument("--tol", type=float, default=0.02)
    ap.add_argument("--lengths", default="0.5,0.75,1,1.25")
    a = ap.parse_args()
    V, T = read_tris(a.mesh)
    normals, area = [], 0.0
    for t in T:
        n = cross(sub(V[t[1]], V[t[0]]), sub(V[t[2]], V[t[0]]))
        l = math.sqrt(dot(n, n))
        area += 0.5 * l
        normals.append(tuple(x / l for x in n) if l > 0 else (0.0, 0.0, 0.0))
    mu = math.sqrt(area / a.quads)
    faces_of = defaultdict(list)
    for i, t in enumerate(T):
        for k in range(3):
            faces_of[tuple(sorted((t[k], t[(k + 1) % 3])))].append(i)
    cos = math.cos(math.radians(a.angle))
    creases = [e for e, fs in faces_of.items() if len(fs) == 2 and dot(normals[fs[0]], normals[fs[1]]) < cos]
    adj = defaultdict(list)
    for x, y in creases:
        adj[x].append(y)
        adj[y].append(x)

    def along(prev, v, dist):
        """The point `dist` along the crease chain from `v`, leaving `prev` behind; stops at a
        junction or an end."""
        acc = 0.0
        while True:
            nxt = [w for w in adj[v] if w != prev]
            if len(adj[v]) != 2 or not nxt:
                return V[v]
            w = nxt[0]
            l = math.dist(V[v], V[w])
            if acc + l >= dist:
                t = (dist - acc) / l
                return tuple(V[v][i] * (1 - t) + V[w][i] * t for i in range(3))
            acc += l
            prev, v = v, w

    total = sum(math.dist(V[x], V[y]) for x, y in creases)
    tol = a.tol * mu
    print(f"{a.mesh}: {len(creases)} crease edges (dihedral > {a.angle} deg), length {total:.4g}; "
          f"at {a.quads} quads mu = {mu:.4g}, tolerance {a.tol} mu")
    for c in (float(x) for x in a.lengths.split(",")):
        covered = 0.0
        half = c * mu / 2
        for x, y in creases:
            l = math.dist(V[x], V[y])
            mid = tuple((V[x][i] + V[y][i]) / 2 for i in range(3))
            if half > l / 2:
                p, q = along(y, x, half - l / 2), along(x, y, half - l / 2)
            else:
                p = tuple(V[x][i] + (mid[i] - V[x][i]) * (1 - 2 * half / l) for i in range(3))
                q = tuple(V[y][i] + (mid[i] - V[y][i]) * (1 - 2 * half / l) for i in range(3))
            d = sub(q, p)
            dd = dot(d, d)
            t = max(0.0, min(1.0, dot(sub(mid, p), d) / dd)) if dd > 0 else 0.0
            s = math.dist(mid, tuple(p[i] + t * d[i] for i in range(3)))
            covered += l * (1.0 if s <= tol else 1.0 - math.sqrt(1.0 - tol / s))
        print(f"  edges of {c:g} mu along the creases: at most {100 * covered / total:.1f}% covered")


if __name__ == "__main__":
    main()
