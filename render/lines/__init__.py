"""Lines: silhouettes, creases and boundaries, found, chained, cut to what shows, and drawn.

* :mod:`.edges`: the edge table of a mesh (built once) and the per-frame
  silhouette walk (:mod:`.silhouette_kernels` culls whole clusters of faces);
* :mod:`.chains`: edges chained into polylines, cut to their visible runs
  against the frame's depth, cleaned of zigzag spurs and hooks, and turned
  into quads with mitred joints (:mod:`.chain_kernels`: the compiled per-frame work);
* :mod:`.visibility`: the depth test of the line samples, run on the GPU;
* :mod:`.line_pass`: the scene's line settings and the pass that draws them.

It imports the mesh package and GL plumbing, never the materials or the scene.
"""
