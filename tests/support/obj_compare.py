#!/usr/bin/env python3
"""Two OBJ meshes compared as sets: the same vertices (their printed digits) and the same
triangles (each as its three vertex positions, rotated to start at the smallest: the winding
kept), in any order. As a program: obj_compare.py A.obj B.obj, exit 0 when equal and not empty."""
import sys


def obj_mesh(path):
    """(vertices as tuples of their printed coordinates, triangles as index triples)."""
    vertices, triangles = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                vertices.append(tuple(line.split()[1:4]))
            elif line.startswith("f "):
                triangles.append(tuple(int(x.split("/")[0]) - 1 for x in line.split()[1:4]))
    return vertices, triangles


def as_sets(vertices, triangles):
    tris = []
    for t in triangles:
        k = [vertices[i] for i in t]
        m = k.index(min(k))
        tris.append(tuple(k[m:] + k[:m]))
    return sorted(vertices), sorted(tris)


def obj_sets(path):
    return as_sets(*obj_mesh(path))


if __name__ == "__main__":
    a, b = obj_sets(sys.argv[1]), obj_sets(sys.argv[2])
    sys.exit(0 if a == b and a[1] else 1)
