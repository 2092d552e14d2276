"""The OBJ that `kinetree skin --out` writes opens as a mesh in trimesh:
faces present and indexing the vertices, one normal per vertex, unit length
and pointing the way trimesh's own normals of the same faces point.

Usage: python check_obj.py MESH.obj VERTICES FACES
"""

import sys

import numpy as np
import trimesh

path, vertices, faces = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
mesh = trimesh.load(path, force="mesh", process=False)
assert isinstance(mesh, trimesh.Trimesh), type(mesh)
assert mesh.vertices.shape == (vertices, 3), mesh.vertices.shape
assert mesh.faces.shape == (faces, 3), mesh.faces.shape
assert mesh.faces.max() < vertices
normals = np.array(
    [[float(x) for x in line.split()[1:4]] for line in open(path) if line.startswith("vn ")]
)
assert normals.shape == (vertices, 3), normals.shape
assert np.allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-9)
# Area-weighted (kinetree) and angle-weighted (trimesh) normals differ a little.
agree = np.einsum("ij,ij->i", normals, mesh.vertex_normals)
assert agree.min() > 0.8, agree.min()
assert mesh.is_winding_consistent
print(f"{path}: {vertices} vertices, {faces} faces, normals agree with trimesh (min cos {agree.min():.3f})")
