#!/usr/bin/env python3
"""Folds in the triangles of a GLB written by quadlod (plain Python, no dependencies):
for each node, its triangle count, triangles that repeat another's three corners, and edges
shared by more than two triangles.

Usage: tools/glb_folds.py FILE.glb
"""
import json, struct, sys
from collections import Counter


def main(path):
    b = open(path, 'rb').read()
    if b[:4] != b'glTF':
        sys.exit(f"{path}: not a GLB file")
    jl = struct.unpack('<I', b[12:16])[0]
    doc = json.loads(b[20:20 + jl])
    bin_ = b[20 + jl + 8:]
    bad = 0
    for ni, node in enumerate(doc['nodes']):
        prim = doc['meshes'][node['mesh']]['primitives'][0]
        acc = doc['accessors'][prim['indices']]
        bv = doc['bufferViews'][acc['bufferView']]
        fmt = {5121: 'B', 5123: 'H', 5125: 'I'}[acc['componentType']]
        size = struct.calcsize(fmt)
        start = bv.get('byteOffset', 0) + acc.get('byteOffset', 0)
        idx = struct.unpack('<%d%s' % (acc['count'], fmt), bin_[start:start + size * acc['count']])
        tris = [idx[i:i + 3] for i in range(0, len(idx), 3)]
        dup = sum(c - 1 for c in Counter(tuple(sorted(t)) for t in tris).values() if c > 1)
        edges = Counter(tuple(sorted((t[i], t[(i + 1) % 3]))) for t in tris for i in range(3))
        many = sum(1 for c in edges.values() if c > 2)
        bad += dup + many
        quads = node.get('extras', {}).get('quads', '?')
        print(f"node {ni} ({quads} quads): {len(tris)} triangles, {dup} repeated, {many} edges with more than two")
    return bad


if __name__ == '__main__':
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(1 if main(sys.argv[1]) else 0)
