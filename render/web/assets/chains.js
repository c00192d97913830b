// A frame's silhouette edges as visible, cleaned polylines: a line-for-line
// port of tamgen's render/lines/chains.py (and camera.to_window), so that the page
// draws the lines the previewer draws.  Once per frame:
//   1. chainEdges: walk the edge set into chains (through vertices where
//      exactly two edges meet; closed loops stay closed);
//   2. visibleRuns: cut the chains where the frame's depth hides them,
//      testing every half pixel (the test of shaders/lines.frag);
//   3. cleanRuns: remove zigzag spurs and tails past T-junctions, drop specks;
//   4. glInstances: per-segment quads with mitred joints and butt ends.
// A classic script (see viewer.js): it defines window.TamChains.
(function () {
  "use strict";

  var LINE_PULL = 0.01, SPUR_TURN_DEG = 150, SPUR_WIDTHS = 5, TAIL_WIDTHS = 10;
  var JOINT_WIDTHS = 1.5, MIN_RUN_WIDTHS = 2;

  // camera.to_window: model points (flat xyz) to window x, y (y down), depth z, clip w;
  // NaN rows at or behind the eye.  mv, proj: column-major Float32Array(16).
  function toWindow(points, mv, proj, width, height, pull) {
    var n = points.length / 3, out = new Float64Array(4 * n);
    for (var i = 0; i < n; i++) {
      var x = points[3 * i], y = points[3 * i + 1], z = points[3 * i + 2];
      var ex = mv[0] * x + mv[4] * y + mv[8] * z + mv[12];
      var ey = mv[1] * x + mv[5] * y + mv[9] * z + mv[13];
      var ez = mv[2] * x + mv[6] * y + mv[10] * z + mv[14];
      if (pull) {
        var norm = Math.max(Math.sqrt(ex * ex + ey * ey + ez * ez), 1e-12);
        ex -= ex / norm * pull; ey -= ey / norm * pull; ez -= ez / norm * pull;
      }
      var cx = proj[0] * ex + proj[4] * ey + proj[8] * ez + proj[12];
      var cy = proj[1] * ex + proj[5] * ey + proj[9] * ez + proj[13];
      var cz = proj[2] * ex + proj[6] * ey + proj[10] * ez + proj[14];
      var cw = proj[3] * ex + proj[7] * ey + proj[11] * ez + proj[15];
      var w = cw > 1e-4 ? cw : NaN;
      out[4 * i] = (cx / w * 0.5 + 0.5) * width;
      out[4 * i + 1] = (0.5 - cy / w * 0.5) * height;
      out[4 * i + 2] = cz / w * 0.5 + 0.5;
      out[4 * i + 3] = w;
    }
    return out;
  }

  // chain_edges: edges is [a0, b0, a1, b1, ...] of vertex indices.
  function chainEdges(edges) {
    var n = edges.length / 2, paths = [], closed = [];
    if (!n) return {paths: paths, closed: closed};
    var verts = Array.from(new Set(edges)).sort(function (a, b) { return a - b; });
    var index = new Map();
    verts.forEach(function (v, i) { index.set(v, i); });
    var local = new Int32Array(2 * n);
    for (var i = 0; i < 2 * n; i++) local[i] = index.get(edges[i]);
    var nv = verts.length, degree = new Int32Array(nv);
    for (i = 0; i < 2 * n; i++) degree[local[i]]++;
    var start = new Int32Array(nv + 1);
    for (i = 0; i < nv; i++) start[i + 1] = start[i] + degree[i];
    // Half-edges sorted stably by vertex: edge order within a vertex, first end first.
    var fill = start.slice(0, nv), adjEdge = new Int32Array(2 * n), adjOther = new Int32Array(2 * n);
    for (var h = 0; h < 2 * n; h++) {
      var e = h >> 1, v = local[h], k = fill[v]++;
      adjEdge[k] = e;
      adjOther[k] = local[h ^ 1];
    }
    var used = new Uint8Array(n);
    function walk(v, k) {
      var path = [v];
      for (;;) {
        var edge = adjEdge[k];
        used[edge] = 1;
        var w = adjOther[k];
        path.push(w);
        if (degree[w] !== 2) return path;
        var a = start[w], b = start[w] + 1;
        k = adjEdge[a] === edge ? b : a;
        if (used[adjEdge[k]]) return path;  // back at the start of a loop
      }
    }
    function global(path) { return path.map(function (p) { return verts[p]; }); }
    for (v = 0; v < nv; v++) {
      if (degree[v] === 2) continue;
      for (k = start[v]; k < start[v + 1]; k++) {
        if (!used[adjEdge[k]]) { paths.push(global(walk(v, k))); closed.push(false); }
      }
    }
    for (e = 0; e < n; e++) {
      if (used[e]) continue;
      v = local[2 * e];
      k = adjEdge[start[v]] === e ? start[v] : start[v] + 1;
      var path = walk(v, k);
      paths.push(global(path));
      closed.push(path[0] === path[path.length - 1]);
    }
    return {paths: paths, closed: closed};
  }

  // visible_runs: window is toWindow's output; depth: Float32Array (h * w), top row first.
  function visibleRuns(win, chains, depth, w, h, step) {
    step = step || 0.5;
    var runs = [];
    chains.paths.forEach(function (path, c) {
      for (var i = 0; i < path.length; i++) if (isNaN(win[4 * path[i]])) return;
      // Samples along the chain: each segment's start and interior steps, then the last vertex.
      var samples = [], vertexOf = [], normals = [];
      for (i = 0; i + 1 < path.length; i++) {
        var a = 4 * path[i], b = 4 * path[i + 1];
        var dx = win[b] - win[a], dy = win[b + 1] - win[a + 1];
        var len = Math.hypot(dx, dy), nseg = Math.max(Math.ceil(len / step), 1);
        var nx = -dy / Math.max(len, 1e-9), ny = dx / Math.max(len, 1e-9);
        var w0 = win[a + 3], w1 = win[b + 3];
        for (var s = 0; s < nseg; s++) {
          var t = s / nseg;
          samples.push([win[a] + t * dx, win[a + 1] + t * dy, win[a + 2] + t * (win[b + 2] - win[a + 2]),
                        1 / (1 / w0 + t * (1 / w1 - 1 / w0))]);
          vertexOf.push(s === 0 ? i : -1);
          normals.push([nx, ny]);
        }
      }
      var last = 4 * path[path.length - 1];
      samples.push([win[last], win[last + 1], win[last + 2], win[last + 3]]);
      vertexOf.push(path.length - 1);
      normals.push(normals[normals.length - 1]);
      var visible = samples.map(function (p, j) {
        var farthest = 0;
        for (var k = -1; k <= 1; k++) {
          var ix = Math.min(Math.max(Math.floor(p[0] + k * normals[j][0]), 0), w - 1);
          var iy = Math.min(Math.max(Math.floor(p[1] + k * normals[j][1]), 0), h - 1);
          farthest = Math.max(farthest, depth[iy * w + ix]);
        }
        return p[2] <= farthest && p[0] >= 0 && p[0] < w && p[1] >= 0 && p[1] < h;
      });
      var spans = [], begin = -1, m = samples.length;
      for (var j = 0; j < m; j++) {
        if (visible[j] && begin < 0) begin = j;
        if (begin >= 0 && (!visible[j + 1] || j === m - 1)) { spans.push([begin, j + 1]); begin = -1; }
      }
      function run(idx, isClosed) {
        var pts = idx.filter(function (q, z) {
          return vertexOf[q] >= 0 || z === 0 || z === idx.length - 1;
        }).map(function (q) { return samples[q]; });
        return {points: pts, closed: isClosed};
      }
      function range(a0, b0) { var r = []; for (var q = a0; q < b0; q++) r.push(q); return r; }
      var closedChain = chains.closed[c];
      if (closedChain && spans.length > 1 && spans[0][0] === 0 && spans[spans.length - 1][1] === m) {
        // The loop's seam is not a visibility change: join its first and last runs.
        var first = spans[0], lastSpan = spans[spans.length - 1];
        var joined = range(lastSpan[0], lastSpan[1]).concat(range(first[0] + 1, first[1]));
        spans = spans.slice(1, -1);
        if (joined.length >= 2) runs.push(run(joined, false));
      }
      var whole = closedChain && spans.length === 1 && spans[0][0] === 0 && spans[0][1] === m;
      spans.forEach(function (sp) {
        if (sp[1] - sp[0] >= 2) runs.push(run(range(sp[0], sp[1]), whole));
      });
    });
    return runs;
  }

  function runLength(points) {
    var total = 0;
    for (var i = 1; i < points.length; i++)
      total += Math.hypot(points[i][0] - points[i - 1][0], points[i][1] - points[i - 1][1]);
    return total;
  }

  // _remove_spurs: drop interior points where the polyline doubles back over a short segment.
  function removeSpurs(pts, lw) {
    var cosLimit = Math.cos(SPUR_TURN_DEG * Math.PI / 180);
    while (pts.length > 2) {
      var len = [], ux = [], uy = [];
      for (var i = 0; i + 1 < pts.length; i++) {
        var dx = pts[i + 1][0] - pts[i][0], dy = pts[i + 1][1] - pts[i][1], l = Math.hypot(dx, dy);
        len.push(l); ux.push(dx / Math.max(l, 1e-12)); uy.push(dy / Math.max(l, 1e-12));
      }
      var tips = [];
      for (i = 0; i + 1 < len.length; i++) {
        var cos = ux[i] * ux[i + 1] + uy[i] * uy[i + 1];
        if (cos < cosLimit && Math.min(len[i], len[i + 1]) < SPUR_WIDTHS * lw) tips.push([cos, i + 1]);
      }
      if (!tips.length) break;
      tips.sort(function (a, b) { return a[0] - b[0] || a[1] - b[1]; });  // worst first, stable
      var taken = new Set(), drop = new Set();
      tips.forEach(function (tp) {
        var k = tp[1];
        if (!taken.has(k - 1) && !taken.has(k + 1)) { taken.add(k); drop.add(k); }
      });
      pts = pts.filter(function (_, k) { return !drop.has(k); });
    }
    return pts;
  }

  // _resample: points every step along a polyline (ends included) and their arc lengths.
  function resample(points, step) {
    var cum = [0];
    for (var i = 1; i < points.length; i++)
      cum.push(cum[i - 1] + Math.hypot(points[i][0] - points[i - 1][0], points[i][1] - points[i - 1][1]));
    var total = cum[cum.length - 1], s = [];
    for (var v = 0; v < total; v += step) s.push(v);
    s.push(total);
    var xy = [], seg = 0, nseg = points.length - 1;
    s.forEach(function (at) {
      while (seg + 1 < nseg && cum[seg + 1] <= at) seg++;
      var t = (at - cum[seg]) / Math.max(cum[seg + 1] - cum[seg], 1e-12);
      xy.push([points[seg][0] + t * (points[seg + 1][0] - points[seg][0]),
               points[seg][1] + t * (points[seg + 1][1] - points[seg][1])]);
    });
    return {xy: xy, s: s};
  }

  // _cut: the part of a polyline between arc lengths lo and hi (all columns).
  function cut(points, lo, hi) {
    var cum = [0];
    for (var i = 1; i < points.length; i++)
      cum.push(cum[i - 1] + Math.hypot(points[i][0] - points[i - 1][0], points[i][1] - points[i - 1][1]));
    function at(s) {
      var k = 0;
      while (k + 1 < points.length - 1 && cum[k + 1] <= s) k++;
      var t = (s - cum[k]) / Math.max(cum[k + 1] - cum[k], 1e-12);
      return points[k].map(function (v, c) { return v + t * (points[k + 1][c] - v); });
    }
    var inner = points.filter(function (_, k) { return cum[k] > lo && cum[k] < hi; });
    return [at(lo)].concat(inner, [at(hi)]);
  }

  // A uniform grid answering radius queries exactly (what cKDTree.query_ball_point does here).
  function Grid(xy, cell) {
    this.cell = cell; this.xy = xy; this.map = new Map();
    for (var i = 0; i < xy.length; i++) {
      var key = Math.floor(xy[i][0] / cell) + "," + Math.floor(xy[i][1] / cell);
      var list = this.map.get(key);
      if (!list) this.map.set(key, list = []);
      list.push(i);
    }
  }
  Grid.prototype.within = function (p, r) {
    var out = [], c = this.cell;
    for (var gx = Math.floor((p[0] - r) / c); gx <= Math.floor((p[0] + r) / c); gx++)
      for (var gy = Math.floor((p[1] - r) / c); gy <= Math.floor((p[1] + r) / c); gy++) {
        var list = this.map.get(gx + "," + gy);
        if (!list) continue;
        for (var i = 0; i < list.length; i++) {
          var q = this.xy[list[i]];
          if (Math.hypot(q[0] - p[0], q[1] - p[1]) <= r) out.push(list[i]);
        }
      }
    return out;
  };

  // _trim_tails: cut each open end that runs on past another line at a T-junction.
  function trimTails(runs, lw) {
    var joint = JOINT_WIDTHS * lw, tail = TAIL_WIDTHS * lw;
    var lengths = runs.map(function (r) { return runLength(r.points); });
    var dense = runs.map(function (r) { return resample(r.points, 0.5); });
    var solid = [];
    for (var k = 0; k < runs.length; k++) if (lengths[k] >= tail) solid.push(k);
    if (!solid.length) return runs.slice();
    var allXY = [], owner = [], arc = [];
    solid.forEach(function (q) {
      dense[q].xy.forEach(function (p, i) { allXY.push(p); owner.push(q); arc.push(dense[q].s[i]); });
    });
    var grid = new Grid(allXY, Math.max(tail, 1));
    function touchesOther(point, radius, self, ownArc, ownGap) {
      var hits = grid.within(point, radius);
      for (var i = 0; i < hits.length; i++) {
        var o = owner[hits[i]];
        if (o !== self || Math.abs(arc[hits[i]] - ownArc) > ownGap) return true;
      }
      return false;
    }
    var out = [], cuts = [];
    runs.forEach(function (r, q) {
      if (r.closed || lengths[q] < tail) { out.push(r); return; }
      var total = lengths[q], xy = dense[q].xy, s = dense[q].s, lo = 0, hi = total;
      [true, false].forEach(function (atStart) {
        var end = atStart ? xy[0] : xy[xy.length - 1];
        if (touchesOther(end, joint, q, atStart ? 0 : total, 3 * joint)) return;
        var order = [];
        for (var i = 0; i < s.length; i++) {
          var fromEnd = atStart ? s[i] : total - s[i];
          if (fromEnd > joint && fromEnd <= Math.min(tail, 0.5 * total)) order.push(i);
        }
        if (atStart) order.reverse();
        for (var j = 0; j < order.length; j++) {
          i = order[j];
          if (Math.hypot(xy[i][0] - end[0], xy[i][1] - end[1]) <= tail &&
              touchesOther(xy[i], 0.5 * joint, q, s[i], 2 * tail)) {
            if (atStart) lo = s[i]; else hi = s[i];
            cuts.push(xy[i]);
            break;
          }
        }
      });
      out.push(lo === 0 && hi === total ? r : {points: cut(r.points, lo, hi), closed: false});
    });
    if (cuts.length) {
      var marks = new Grid(cuts, Math.max(tail, 1));
      out.forEach(function (r, q) {
        if (r && !r.closed && lengths[q] < tail) {
          for (var i = 0; i < dense[q].xy.length; i++)
            if (marks.within(dense[q].xy[i], tail).length) { out[q] = null; break; }
        }
      });
    }
    return out;
  }

  // clean_runs: spurs, tails, specks (null where a run is dropped).
  function cleanRuns(runs, lineWidth) {
    var lw = Math.max(lineWidth, 1);
    var spurless = runs.map(function (r) { return {points: removeSpurs(r.points, lw), closed: r.closed}; });
    return trimTails(spurless, lw).filter(function (r) {
      return r && r.points.length >= 2 && runLength(r.points) >= MIN_RUN_WIDTHS * lw;
    });
  }

  // gl_instances: prev, p0, p1, next of every segment (x, y up, z, w): Float32Array (n * 16).
  function glInstances(runs, height) {
    var rows = [];
    runs.forEach(function (r) {
      var p = r.points.map(function (q) { return [q[0], height - q[1], q[2], q[3]]; }), n = p.length;
      for (var i = 0; i + 1 < n; i++) {
        var prev, next;
        if (r.closed && n > 3) {
          prev = i === 0 ? p[n - 2] : p[i - 1];
          next = i + 2 < n ? p[i + 2] : p[1];
        } else {
          prev = i === 0 ? p[0] : p[i - 1];
          next = i + 2 < n ? p[i + 2] : p[n - 1];
        }
        rows.push(prev, p[i], p[i + 1], next);
      }
    });
    var out = new Float32Array(rows.length * 4);
    rows.forEach(function (q, i) { out.set(q, 4 * i); });
    return {data: out, count: rows.length / 4};
  }

  // frame_runs for one line set.
  function frameRuns(points, edgePairs, mv, proj, depth, w, h, lineWidth) {
    var win = toWindow(points, mv, proj, w, h, LINE_PULL);
    return cleanRuns(visibleRuns(win, chainEdges(edgePairs), depth, w, h), lineWidth);
  }

  window.TamChains = {toWindow: toWindow, chainEdges: chainEdges, visibleRuns: visibleRuns,
                      cleanRuns: cleanRuns, glInstances: glInstances, frameRuns: frameRuns};
})();
