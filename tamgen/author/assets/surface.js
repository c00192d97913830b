// Surface texture coordinates (lapped patches along a direction field) for the web
// viewer, drawn as the previewer draws them (render/surface.py SurfaceDraw): one
// vertex per face corner, faces grouped by how many patch layers can show on them,
// one draw call per group with the sketch program compiled for that many layers
// (SURFACE_UV = 1, SURFACE_LAYERS = 1..3).  The server sends the arrays
// (tamgen/author/surface.py); this file is kept apart from viewer.js, which only
// calls tamViewer.surface where it exists, so that it can give way to the web
// export's own surface mode.
(function () {
  "use strict";

  // The body of GET api/surface: header length, JSON header, float32 columns.
  function decode(buf) {
    var n = new DataView(buf).getUint32(0, true);
    var head = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
    var base = 4 + n, arrays = {};
    Object.keys(head.columns).forEach(function (name) {
      var c = head.columns[name];
      arrays[name] = new Float32Array(buf, base + c[0], head.vertices * c[1]);
    });
    return {head: head, groups: head.groups, arrays: arrays, gpu: null};
  }

  function upload(gl, s) {
    if (s.gpu && s.gpu.gl === gl) return s.gpu;
    var buffers = {};
    Object.keys(s.arrays).forEach(function (name) {
      var b = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, b);
      gl.bufferData(gl.ARRAY_BUFFER, s.arrays[name], gl.STATIC_DRAW);
      buffers[name] = {buffer: b, size: s.head.columns[name][1]};
    });
    s.gpu = {gl: gl, buffers: buffers, vaos: {}};
    return s.gpu;
  }

  function vao(gl, s, info) {
    var g = upload(gl, s), key = info.surfaceKey || (info.surfaceKey = Math.random());
    if (g.vaos[key]) return g.vaos[key];
    var v = gl.createVertexArray();
    gl.bindVertexArray(v);
    Object.keys(g.buffers).forEach(function (name) {
      var loc = gl.getAttribLocation(info.prog, name);
      if (loc < 0) return;
      gl.bindBuffer(gl.ARRAY_BUFFER, g.buffers[name].buffer);
      gl.enableVertexAttribArray(loc);
      gl.vertexAttribPointer(loc, g.buffers[name].size, gl.FLOAT, false, 0, 0);
    });
    gl.bindVertexArray(null);
    g.vaos[key] = v;
    return v;
  }

  window.tamSurface = {decode: decode};

  function install() {
    if (!window.tamViewer) return false;
    tamViewer.surface = {
      // The sketch program for 1, 2 and 3 layers (null where no face needs it).
      programs: function (s, defines, compile) {
        var used = {};
        s.groups.forEach(function (g) { used[g[0]] = true; });
        return [1, 2, 3].map(function (k) {
          if (!used[k]) return null;
          var d = {};
          Object.keys(defines).forEach(function (x) { d[x] = defines[x]; });
          d.SURFACE_UV = 1; d.SURFACE_LAYERS = k; d.MESH_UV = 0;
          return compile("sketch", d);
        });
      },
      // Scene._surface_uniforms, with the values the server computed for the pack.
      uniforms: function (gl, info, u) {
        if (!u) return;
        var loc = info.uniforms;
        if (loc.u_uv_scale) gl.uniform1f(loc.u_uv_scale, u.u_uv_scale);
        if (loc.u_hatch_axis) gl.uniform2f(loc.u_hatch_axis, u.u_hatch_axis[0], u.u_hatch_axis[1]);
        if (loc.u_blend) gl.uniform1f(loc.u_blend, u.u_blend);
        if (loc.u_border_soft) gl.uniform1f(loc.u_border_soft, u.u_border_soft);
      },
      draw: function (gl, infos, s) {
        s.groups.forEach(function (g) {
          var info = infos[g[0] - 1];
          gl.useProgram(info.prog);
          gl.bindVertexArray(vao(gl, s, info));
          gl.drawArrays(gl.TRIANGLES, g[1], g[2]);
        });
        gl.bindVertexArray(null);
      }
    };
    return true;
  }
  window.tamSurface.install = install;
})();
