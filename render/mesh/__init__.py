"""Meshes: reading, repairing and preparing triangles for drawing.

* :mod:`.meshes`: any file trimesh reads (OBJ, PLY, STL, OFF, GLB/glTF) or a
  bundled model, centred and scaled into the unit sphere, turned so its up
  axis points up, inside-out shells flipped (``resolve_mesh``, ``orient``);
* :mod:`.data`: :class:`~.data.MeshData`, the arrays every stage shares;
* :mod:`.normals`: normals split by the smoothing angle, welded topology;
* :mod:`.weld`: coinciding vertices merged;
* :mod:`.refine`: long edges split (for the surface parametrisation);
* :mod:`.models`: the bundled models by name, built by :mod:`.shapes` and :mod:`.vehicles`.

It imports only the previewer's errors: everything else builds on it.
"""
