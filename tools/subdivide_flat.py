#!/usr/bin/env python3
"""tools/subdivide_flat.py IN OUT.obj [TIMES]: IN subdivided 1-to-4 at its edge midpoints TIMES times (default 1),
the new vertices on the old facets: the same surface with more, flat, faces. Needs the mcgim Python module."""
import os
import sys

import numpy as np

import mcgim


def subdivide(v, f):
    """Each face split into four at its edges' midpoints (one new vertex per edge)."""
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    key = np.sort(edges, axis=1)
    unique, inverse = np.unique(key, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    mid = len(v) + inverse.reshape(3, -1).T  # per face: the midpoints of edges 01, 12, 20
    v = np.concatenate([v, (v[unique[:, 0]] + v[unique[:, 1]]) / 2])
    a, b, c = f[:, 0], f[:, 1], f[:, 2]
    ab, bc, ca = mid[:, 0], mid[:, 1], mid[:, 2]
    f = np.concatenate([np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    return v, f


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__.splitlines()[0])
    mesh = mcgim.load_mesh(sys.argv[1])
    v, f = np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)
    for _ in range(int(sys.argv[3]) if len(sys.argv) == 4 else 1):
        v, f = subdivide(v, f)
    tmp = sys.argv[2] + ".tmp"
    with open(tmp, "w") as out:
        np.savetxt(out, v, fmt="v %.9g %.9g %.9g")
        np.savetxt(out, f + 1, fmt="f %d %d %d")
    os.replace(tmp, sys.argv[2])


if __name__ == "__main__":
    main()
