// tamgen's WebGL2 viewer: a tonal art map on a mesh, as `tamgen view` draws it.
//
// The frame is the previewer's (render/scene.py): the shaded mesh into a
// multisampled framebuffer, then the silhouette edges as screen-space quads,
// hidden-line tested in the shader against the mesh's depth (resolved into a
// texture, since WebGL2 cannot sample a multisampled one).  The shaders are
// GLSL ES 3.00 translated at export time from tamgen's shaders/ folder
// (tamgen-shaders.js); the camera, light and silhouette walk below are
// line-for-line ports of render/camera.py and render/lines/edges.py, and chains.js
// ports render/lines/chains.py (the lines' chaining, visibility cut and clean-up).
// A classic script, not a module: browsers run modules from file:// only
// with a server, and this page must open with a double click.
(function () {
  "use strict";

  var DEFAULTS = {
    mode: "sketch", light: [30, 30], rotate: [0, 15], zoom: 1, silhouettes: true,
    perPixel: false, meshUV: false, surface: false, lineWidth: 2, ambient: 0.1, strokeScale: 1,
    tone: "threshold", contrast: 1, textureTone: true,
    uvRepeat: 4, paper: [255, 255, 255], ink: [0, 0, 0], lineColor: [0, 0, 0],
    toonColor: [224, 160, 64], shadow: 0.55, threshold: 0.5, model: 0, pack: 0, ui: true
  };
  var DRAG_DEG_PER_PX = 0.5, KEY_STEP_DEG = 5, FOV_Y_DEG = 30, MARGIN = 1.08;
  var RAD = Math.PI / 180;

  var api = window.tamViewer = {
    ready: false, frames: 0, firstFrameMs: null, error: null, state: null,
    // Milliseconds since navigation: scripts parsed, pack decoded, first frame.
    timings: {script: performance.now()}
  };

  function showMessage(text) {
    var box = document.getElementById("message");
    document.getElementById("message-text").textContent = text;
    box.className = "shown";
    api.error = text;
  }

  // ---------------------------------------------------------------- camera (render/camera.py)

  function rotation(yaw, pitch) {  // row-major 3x3: pitch about +x after yaw about +y
    var y = yaw * RAD, p = pitch * RAD;
    var ry = [[Math.cos(y), 0, Math.sin(y)], [0, 1, 0], [-Math.sin(y), 0, Math.cos(y)]];
    var rx = [[1, 0, 0], [0, Math.cos(p), -Math.sin(p)], [0, Math.sin(p), Math.cos(p)]];
    var r = [[0, 0, 0], [0, 0, 0], [0, 0, 0]];
    for (var i = 0; i < 3; i++) for (var j = 0; j < 3; j++)
      for (var k = 0; k < 3; k++) r[i][j] += rx[i][k] * ry[k][j];
    return r;
  }

  function lightDirection(az, el) {
    az *= RAD; el *= RAD;
    return [Math.cos(el) * Math.sin(az), Math.sin(el), Math.cos(el) * Math.cos(az)];
  }

  function cameraDistance(w, h, zoom) {
    var halfY = FOV_Y_DEG * RAD / 2;
    var halfX = Math.atan(Math.tan(halfY) * w / h);
    return MARGIN / Math.sin(Math.min(halfX, halfY)) / zoom;
  }

  function viewSetup(w, h, yaw, pitch, zoom) {
    var d = cameraDistance(w, h, zoom), r = rotation(yaw, pitch);
    var near = Math.max(d - 1.5, 0.02), far = d + 1.5, f = 1 / Math.tan(FOV_Y_DEG * RAD / 2);
    // Column-major, as GL takes them.
    var mv = new Float32Array([r[0][0], r[1][0], r[2][0], 0, r[0][1], r[1][1], r[2][1], 0,
                               r[0][2], r[1][2], r[2][2], 0, 0, 0, -d, 1]);
    var proj = new Float32Array(16);
    proj[0] = f / (w / h); proj[5] = f; proj[10] = (far + near) / (near - far); proj[11] = -1;
    proj[14] = 2 * far * near / (near - far);
    var normal = new Float32Array([r[0][0], r[1][0], r[2][0], r[0][1], r[1][1], r[2][1],
                                   r[0][2], r[1][2], r[2][2]]);
    var eye = [r[2][0] * d, r[2][1] * d, r[2][2] * d];  // r^T (0, 0, d)
    return {mv: mv, proj: proj, normal: normal, eye: eye, distance: d};
  }

  // ---------------------------------------------------------------- data

  function bytes(b64) {
    var bin = atob(b64), out = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }
  function typed(b64, kind) {
    var buf = bytes(b64).buffer;
    if (kind === "f32") return new Float32Array(buf);
    if (kind === "u16") return new Uint16Array(buf);
    if (kind === "u32") return new Uint32Array(buf);
    return new Uint8Array(buf);
  }

  function decodeMesh(rec) {
    var e = rec.edges;
    return {
      name: rec.name, triangles: rec.triangles, closed: rec.closed,
      position: typed(rec.position, "f32"), normal: typed(rec.normal, "f32"),
      uv: rec.uv ? typed(rec.uv, "f32") : null,
      color: rec.color ? typed(rec.color, "u8") : null,
      index: typed(rec.index, rec.index_type), indexType: rec.index_type,
      surface: rec.surface ? decodeSurface(rec.surface) : null,
      edges: {
        points: typed(e.points, "f32"), edges: typed(e.edges, e.edges_type),
        pairEdge: typed(e.pair_edge, e.pair_edge_type), pairA: typed(e.pair_a, e.pair_a_type),
        pairB: typed(e.pair_b, e.pair_b_type), faceNormals: typed(e.face_normals, "f32"),
        faceOffsets: typed(e.face_offsets, "f32"), nonManifold: e.non_manifold
      }
    };
  }

  // Lapped surface coordinates (render/surface/draw.py surface_vertices): one vertex per
  // corner that differs, each layer's coordinates and frayed distance, and the
  // triangles grouped by how many layers can show on them ([layers, first, count]).
  function decodeSurface(rec) {
    return {
      position: typed(rec.position, "f32"), normal: typed(rec.normal, "f32"),
      color: rec.color ? typed(rec.color, "u8") : null,
      uv0: typed(rec.uv0, "f32"), uv1: typed(rec.uv1, "f32"), uv2: typed(rec.uv2, "f32"),
      distance: typed(rec.distance, "f32"), groups: rec.groups, triangles: rec.triangles,
      index: typed(rec.index, rec.index_type), indexType: rec.index_type
    };
  }

  // The previewer's silhouette walk (EdgeTable.silhouettes): the edges between a
  // front- and a back-facing face, facing taken from the eye point; returned as
  // their welded vertex pairs [a0, b0, a1, b1, ...] in the previewer's order.
  function silhouetteEdges(et, eye) {
    var nf = et.faceOffsets.length, front = new Uint8Array(nf), n = et.faceNormals;
    for (var g = 0; g < nf; g++)
      front[g] = (n[3 * g] * eye[0] + n[3 * g + 1] * eye[1] + n[3 * g + 2] * eye[2]) >
        et.faceOffsets[g] ? 1 : 0;
    var ids = [];
    for (var i = 0; i < et.pairA.length; i++)
      if (front[et.pairA[i]] !== front[et.pairB[i]]) ids.push(et.pairEdge[i]);
    if (et.nonManifold) {
      ids = Array.from(new Set(ids)).sort(function (a, b) { return a - b; });
    }
    var pairs = new Array(2 * ids.length);
    for (var k = 0; k < ids.length; k++) {
      pairs[2 * k] = et.edges[2 * ids[k]]; pairs[2 * k + 1] = et.edges[2 * ids[k] + 1];
    }
    return pairs;
  }

  // PNG decoding runs off the main thread; it starts before the GL context
  // exists (creating one can take the GPU process a second).
  // flipY: row 0 of the texture is the PNG's last row, as the previewer uploads it.
  function pngBitmap(b64) {
    return createImageBitmap(new Blob([bytes(b64)], {type: "image/png"}),
      {premultiplyAlpha: "none", colorSpaceConversion: "none", imageOrientation: "flipY"});
  }

  // {images: [k][m], index: [m][k] or null}: the pack's RGB images and the threshold
  // map's stroke-number images, decoded.
  function decodePack(rec) {
    if (!rec.bitmaps) {
      api.timings.packStart = api.timings.packStart || performance.now();
      var images = Promise.all(rec.images.map(function (imgs) {
        return Promise.all(imgs.map(pngBitmap));
      }));
      var index = rec.thresholds ? Promise.all(rec.thresholds.map(function (level) {
        return Promise.all(level.map(function (interval) { return pngBitmap(interval.index); }));
      })) : Promise.resolve(null);
      rec.bitmaps = Promise.all([images, index]).then(function (both) {
        api.timings.decoded = api.timings.decoded || performance.now();
        return {images: both[0], index: both[1]};
      });
    }
    return rec.bitmaps;
  }

  function roundHalfEven(x) {  // numpy's rounding, so ramp colours match the previewer's
    var r = Math.round(x);
    return (Math.abs(x % 1) === 0.5 && r % 2 !== 0) ? r - 1 : r;
  }

  // ---------------------------------------------------------------- state from the URL

  function parseState(data) {
    var s = JSON.parse(JSON.stringify(DEFAULTS)), q = new URLSearchParams(location.search);
    function pair(key, into) {
      if (!q.has(key)) return;
      var v = q.get(key).split(",").map(Number);
      if (v.length === 2 && isFinite(v[0]) && isFinite(v[1])) s[into] = v;
    }
    function index(key, list) {
      if (!q.has(key)) return;
      var v = q.get(key), i = list.findIndex(function (x) { return x.name === v; });
      if (i >= 0) s[key] = i;
    }
    function flag(key, into) { if (q.has(key)) s[into] = q.get(key) !== "0"; }
    if (q.get("mode") === "toon" || q.get("mode") === "sketch") s.mode = q.get("mode");
    if (q.get("tone") === "blend" || q.get("tone") === "threshold") s.tone = q.get("tone");
    if (q.has("contrast") && Number(q.get("contrast")) > 0) s.contrast = Number(q.get("contrast"));
    pair("light", "light"); pair("rotate", "rotate");
    if (q.has("zoom") && Number(q.get("zoom")) > 0) s.zoom = Number(q.get("zoom"));
    if (q.has("linewidth") && Number(q.get("linewidth")) > 0)
      s.lineWidth = Number(q.get("linewidth"));
    flag("silhouettes", "silhouettes"); flag("perpixel", "perPixel"); flag("ui", "ui");
    s.meshUV = q.get("uv") === "mesh";
    // Surface coordinates: the export's own choice (--uv surface), or ?uv=surface / screen.
    s.surface = q.has("uv") ? q.get("uv") === "surface" : data.uv === "surface";
    index("model", data.meshes); index("pack", data.packs);
    s.initial = {light: s.light.slice(), rotate: s.rotate.slice(), zoom: s.zoom};
    return s;
  }

  // ---------------------------------------------------------------- GL

  function start() {
    var data = window.TAMGEN_DATA, sources = window.TAMGEN_SHADERS;
    if (!data || !sources) {
      showMessage("tamgen-data.js or tamgen-shaders.js is missing beside index.html; " +
                  "export the page again with `tamgen export PACK --format web`.");
      return;
    }
    var first = parseState(data);
    if (window.createImageBitmap && !data.packs[first.pack].live) decodePack(data.packs[first.pack]);
    var canvas = document.getElementById("view");
    // The drawing buffer gets its size before the context exists: resizing it after
    // makes SwiftShader allocate it twice (0.5-0.7 s of a 3 s first frame).
    var dpr0 = window.devicePixelRatio || 1;
    canvas.width = Math.max(1, Math.round(canvas.clientWidth * dpr0));
    canvas.height = Math.max(1, Math.round(canvas.clientHeight * dpr0));
    var gl = canvas.getContext("webgl2", {antialias: false, depth: false, alpha: false,
                                          preserveDrawingBuffer: true});
    api.timings.context = performance.now();
    if (!gl) {
      showMessage("This page needs WebGL2, which this browser does not offer or has " +
                  "switched off. Open it in a current Firefox, Chrome, Edge or Safari, " +
                  "and make sure hardware acceleration (or WebGL) is enabled.");
      return;
    }
    var state = api.state = first;
    // Decoded on first use: a gallery page carries every bundled model.
    var decoded = [];
    function meshAt(i) { return decoded[i] || (decoded[i] = decodeMesh(data.meshes[i])); }
    var programs = {}, packTextures = {}, ramp = null, rampKey = null, targets = null;
    var gpuMesh = null, lineGpu = null;
    var pending = false, packLoading = null;

    function compile(name, defines) {
      var key = name + JSON.stringify(defines);
      if (programs[key]) return programs[key];
      var prog = gl.createProgram();
      ["vert", "frag"].forEach(function (stage) {
        var src = sources[name + "." + stage], cut = src.indexOf("\n") + 1;
        var head = Object.keys(defines).map(function (k) {
          return "#define " + k + " " + defines[k] + "\n";
        }).join("");
        var sh = gl.createShader(stage === "vert" ? gl.VERTEX_SHADER : gl.FRAGMENT_SHADER);
        gl.shaderSource(sh, src.slice(0, cut) + head + src.slice(cut));
        gl.compileShader(sh);
        if (!gl.getShaderParameter(sh, gl.COMPILE_STATUS))
          throw new Error(name + "." + stage + ": " + gl.getShaderInfoLog(sh));
        gl.attachShader(prog, sh);
      });
      gl.linkProgram(prog);
      if (!gl.getProgramParameter(prog, gl.LINK_STATUS) && !gl.isContextLost())
        throw new Error(name + ": " + gl.getProgramInfoLog(prog));
      var info = {prog: prog, uniforms: {}, vao: null, meshId: null};
      var n = gl.getProgramParameter(prog, gl.ACTIVE_UNIFORMS);
      for (var i = 0; i < n; i++) {
        var u = gl.getActiveUniform(prog, i), base = u.name.replace(/\[0\]$/, "");
        info.uniforms[base] = gl.getUniformLocation(prog, u.name);
      }
      programs[key] = info;
      return info;
    }

    // A buffer of static data, for the mesh's and the surface's vertex columns.
    function buffer(target, arr) {
      var b = gl.createBuffer();
      gl.bindBuffer(target, b);
      gl.bufferData(target, arr, gl.STATIC_DRAW);
      return b;
    }
    // Vertex colours as bytes -> floats in 0..1 (null where the mesh has none).
    function unitColors(rgb8) {
      if (!rgb8) return null;
      var colors = new Float32Array(rgb8.length);
      for (var i = 0; i < colors.length; i++) colors[i] = rgb8[i] / 255;
      return colors;
    }
    function uploadMesh(m) {
      if (gpuMesh && gpuMesh.mesh === m) return gpuMesh;
      if (gpuMesh) ["position", "normal", "uv", "color", "index"].forEach(function (k) {
        if (gpuMesh[k]) gl.deleteBuffer(gpuMesh[k]);
      });
      var colors = unitColors(m.color);
      gpuMesh = {
        mesh: m, id: Math.random(),
        position: buffer(gl.ARRAY_BUFFER, m.position), normal: buffer(gl.ARRAY_BUFFER, m.normal),
        uv: m.uv ? buffer(gl.ARRAY_BUFFER, m.uv) : null,
        color: colors ? buffer(gl.ARRAY_BUFFER, colors) : null,
        index: buffer(gl.ELEMENT_ARRAY_BUFFER, m.index),
        count: m.index.length, type: m.indexType === "u16" ? gl.UNSIGNED_SHORT : gl.UNSIGNED_INT
      };
      return gpuMesh;
    }

    function meshVao(info, g) {
      if (info.vao && info.meshId === g.id) return info.vao;
      if (info.vao) gl.deleteVertexArray(info.vao);
      var vao = gl.createVertexArray();
      gl.bindVertexArray(vao);
      [["in_position", g.position, 3, [0, 0, 0]], ["in_normal", g.normal, 3, [0, 0, 1]],
       ["in_uv", g.uv, 2, [0, 0]], ["in_color", g.color, 3, [1, 1, 1]]].forEach(function (a) {
        var loc = gl.getAttribLocation(info.prog, a[0]);
        if (loc < 0) return;
        if (a[1]) {
          gl.bindBuffer(gl.ARRAY_BUFFER, a[1]);
          gl.enableVertexAttribArray(loc);
          gl.vertexAttribPointer(loc, a[2], gl.FLOAT, false, 0, 0);
        } else {  // what the previewer uploads for a mesh without it
          gl.disableVertexAttribArray(loc);
          if (a[2] === 3) gl.vertexAttrib3f(loc, a[3][0], a[3][1], a[3][2]);
          else gl.vertexAttrib2f(loc, a[3][0], a[3][1]);
        }
      });
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, g.index);
      gl.bindVertexArray(null);
      info.vao = vao; info.meshId = g.id;
      return vao;
    }

    // Sampling of a texture whose mip chain is exactly the pack's levels: GL must
    // not look below the coarsest (TEXTURE_MAX_LEVEL), trilinear, tiled.
    // target: TEXTURE_2D (the pack's images) or TEXTURE_2D_ARRAY (its threshold map).
    function mipChainSampling(levels, target) {
      target = target || gl.TEXTURE_2D;
      gl.texParameteri(target, gl.TEXTURE_BASE_LEVEL, 0);
      gl.texParameteri(target, gl.TEXTURE_MAX_LEVEL, levels - 1);
      gl.texParameteri(target, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
      gl.texParameteri(target, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
      gl.texParameteri(target, gl.TEXTURE_WRAP_S, gl.REPEAT);
      gl.texParameteri(target, gl.TEXTURE_WRAP_T, gl.REPEAT);
    }

    // The pack's levels as the textures' own mip chain, uploaded level by level:
    // never regenerated (each coarser level has fewer strokes, not blurrier ones).
    function loadPack(i) {
      if (packTextures[i]) return Promise.resolve(packTextures[i]);
      var rec = data.packs[i];
      var levels = rec.sizes.length;
      if (rec.live) return Promise.resolve(uploadLivePack(i, rec));
      return decodePack(rec).then(function (bitmaps) {
        api.timings.decoded = api.timings.decoded || performance.now();
        var textures = bitmaps.images.map(function (lv) {
          var tex = gl.createTexture();
          gl.bindTexture(gl.TEXTURE_2D, tex);
          gl.texStorage2D(gl.TEXTURE_2D, levels, gl.RGB8, rec.sizes[0], rec.sizes[0]);
          for (var m = 0; m < levels; m++) {
            gl.texSubImage2D(gl.TEXTURE_2D, m, 0, 0, rec.sizes[m], rec.sizes[m], gl.RGB,
                             gl.UNSIGNED_BYTE, lv[m]);
            lv[m].close();
          }
          mipChainSampling(levels);
          return tex;
        });
        delete rec.bitmaps;
        var thresholds = rec.thresholds ? uploadThresholds(rec, textures, bitmaps.index) : null;
        if (api.timings.pack === undefined) api.timings.pack = performance.now();
        packTextures[i] = {textures: textures, thresholds: thresholds, tones: rec.tones,
                           tile: rec.sizes[0], levels: levels, measured: rec.measured};
        return packTextures[i];
      });
    }

    // The threshold map as the previewer uploads it (tamgen.threshold.tone_layers,
    // render/textures.upload_thresholds): a 2D array texture, layer k = the interval
    // from tone k-1 (paper for k = 0) to tone k, RGBA = (lighter tone, darker tone,
    // start and end of the texel's stroke span), the pack's levels as mip chain.  The
    // tones are read back from the pack's own uploaded textures (bit for bit); the
    // spans come as each texel's stroke number (a PNG, high byte in R, low in G) and
    // a table of the strokes' spans (16 bits, in tamgen-data.js).  Exact where
    // EXT_texture_norm16 exists, else 32-bit floats (filterable with
    // OES_texture_float_linear) or half floats.
    var norm16 = gl.getExtension("EXT_texture_norm16");
    var floatLinear = gl.getExtension("OES_texture_float_linear");
    api.thresholdFormat = norm16 ? "RGBA16" : floatLinear ? "RGBA32F" : "RGBA16F";
    function halfBits(v) {  // v in [0, 1]
      if (v < 6.104e-5) return Math.round(v / 5.96046e-8);
      var e = Math.floor(Math.log2(v)), m = Math.round((v / Math.pow(2, e) - 1) * 1024);
      if (m === 1024) { e += 1; m = 0; }
      return ((e + 15) << 10) | m;
    }
    function readTexture(tex, level, size) {  // RGBA bytes, rows bottom first
      var fb = gl.createFramebuffer(), px = new Uint8Array(4 * size * size);
      gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
      gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, level);
      gl.readPixels(0, 0, size, size, gl.RGBA, gl.UNSIGNED_BYTE, px);
      gl.bindFramebuffer(gl.FRAMEBUFFER, null);
      gl.deleteFramebuffer(fb);
      return px;
    }
    function readBitmap(bitmap, size, scratch) {  // an RGB PNG's bytes, rows bottom first
      gl.bindTexture(gl.TEXTURE_2D, scratch);
      gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA8, size, size, 0, gl.RGBA, gl.UNSIGNED_BYTE, bitmap);
      bitmap.close();
      return readTexture(scratch, 0, size);
    }
    // Each texel's (start, end) of interval k at level m, as two Uint16Arrays: from a
    // live pack's raw spans (rec.spans[m]: tones x texels x 2, rows bottom first), or
    // from the export's stroke numbers (index[m][k], a PNG) and span tables.
    function intervalSpans(rec, index, m, k, texels, scratch) {
      var start = new Uint16Array(texels), end = new Uint16Array(texels), i;
      if (rec.spans) {
        var sp = rec.spans[m], o = 2 * k * texels;
        for (i = 0; i < texels; i++) { start[i] = sp[o + 2 * i]; end[i] = sp[o + 2 * i + 1]; }
        return [start, end];
      }
      var ids = readBitmap(index[m][k], rec.sizes[m], scratch);
      var s0 = typed(rec.thresholds[m][k].start, "u16"), e0 = typed(rec.thresholds[m][k].end, "u16");
      for (i = 0; i < texels; i++) {
        var j = ids[4 * i] * 256 + ids[4 * i + 1];
        start[i] = s0[j]; end[i] = e0[j];
      }
      return [start, end];
    }
    function uploadThresholds(rec, textures, index) {
      var n = rec.tones, levels = rec.sizes.length, tex = gl.createTexture();
      var fmt = norm16 ? norm16.RGBA16_EXT : floatLinear ? gl.RGBA32F : gl.RGBA16F;
      var type = norm16 ? gl.UNSIGNED_SHORT : floatLinear ? gl.FLOAT : gl.HALF_FLOAT;
      var scratch = gl.createTexture();
      // The tones' texels: read back from the GPU, or (a live pack) from its own RGB
      // levels, which are exactly what was uploaded.
      var stride = rec.rgb ? 3 : 4;
      gl.bindTexture(gl.TEXTURE_2D_ARRAY, tex);
      gl.texStorage3D(gl.TEXTURE_2D_ARRAY, levels, fmt, rec.sizes[0], rec.sizes[0], n);
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
      for (var m = 0; m < levels; m++) {
        var size = rec.sizes[m], texels = size * size;
        var tones = rec.rgb ? rec.rgb.map(function (lv) { return lv[m]; })
          : textures.map(function (t) { return readTexture(t, m, size); });
        var out = floatLinear && !norm16 ? new Float32Array(4 * n * texels)
          : new Uint16Array(4 * n * texels);
        for (var k = 0; k < n; k++) {
          var spans = intervalSpans(rec, index, m, k, texels, scratch);
          var start = spans[0], end = spans[1];
          var dark = tones[Math.floor(k / 3)], dc = k % 3;
          var light = k ? tones[Math.floor((k - 1) / 3)] : null, lc = (k - 1) % 3;
          for (var i = 0; i < texels; i++) {
            var o = 4 * (k * texels + i);
            var v = [257 * (light ? light[stride * i + lc] : 255), 257 * dark[stride * i + dc],
                     start[i], end[i]];
            for (var c = 0; c < 4; c++) {
              out[o + c] = norm16 ? v[c] : floatLinear ? v[c] / 65535 : halfBits(v[c] / 65535);
            }
          }
        }
        gl.bindTexture(gl.TEXTURE_2D_ARRAY, tex);
        gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, m, 0, 0, 0, size, size, n, gl.RGBA, type, out);
      }
      gl.deleteTexture(scratch);
      gl.bindTexture(gl.TEXTURE_2D_ARRAY, tex);
      mipChainSampling(levels, gl.TEXTURE_2D_ARRAY);
      return tex;
    }

    // The previewer's surface quality setting (render/surface/draw.py): quality
    // (anisotropic, trilinear, the layers' handover) on a GPU, speed
    // where WebGL rasterises on the CPU (SwiftShader, llvmpipe).
    var anisoExt = gl.getExtension("EXT_texture_filter_anisotropic");
    var softwareGl = (function () {
      var info = gl.getExtension("WEBGL_debug_renderer_info");
      var name = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
      return /swiftshader|llvmpipe|softpipe|swrast|lavapipe/i.test(name);
    })();
    var surfaceQuality = !softwareGl;
    api.surfaceQuality = surfaceQuality ? "quality" : "speed";
    // The textures' anisotropic filtering on surface coordinates (draw.py
    // surface_anisotropy); the anisotropic programs choose their level for it.
    var surfaceAnisotropy = surfaceQuality && anisoExt
      ? Math.min(16, gl.getParameter(anisoExt.MAX_TEXTURE_MAX_ANISOTROPY_EXT)) : 1;

    function ensureTargets(w, h) {
      if (targets && targets.w === w && targets.h === h) return targets;
      if (targets) {
        gl.deleteFramebuffer(targets.fbo); gl.deleteFramebuffer(targets.depthFbo);
        gl.deleteFramebuffer(targets.linesFbo); gl.deleteRenderbuffer(targets.color);
        gl.deleteRenderbuffer(targets.depth); gl.deleteTexture(targets.depthTex);
        gl.deleteFramebuffer(targets.resolveFbo); gl.deleteRenderbuffer(targets.resolve);
        if (targets.depthCopy) {
          gl.deleteFramebuffer(targets.depthCopy.fbo); gl.deleteTexture(targets.depthCopy.tex);
          gl.deleteVertexArray(targets.depthCopy.vao);
        }
      }
      var samples = Math.min(4, gl.getParameter(gl.MAX_SAMPLES));
      var color = gl.createRenderbuffer();
      gl.bindRenderbuffer(gl.RENDERBUFFER, color);
      gl.renderbufferStorageMultisample(gl.RENDERBUFFER, samples, gl.RGBA8, w, h);
      var depth = gl.createRenderbuffer();
      gl.bindRenderbuffer(gl.RENDERBUFFER, depth);
      gl.renderbufferStorageMultisample(gl.RENDERBUFFER, samples, gl.DEPTH_COMPONENT24, w, h);
      var fbo = gl.createFramebuffer();
      gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
      gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.RENDERBUFFER, color);
      gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, depth);
      // The lines read the mesh's depth as a texture: resolved, since WebGL2
      // cannot sample a multisampled one, and not attached while they draw.
      var depthTex = gl.createTexture();
      gl.bindTexture(gl.TEXTURE_2D, depthTex);
      gl.texStorage2D(gl.TEXTURE_2D, 1, gl.DEPTH_COMPONENT24, w, h);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
      var depthFbo = gl.createFramebuffer();
      gl.bindFramebuffer(gl.FRAMEBUFFER, depthFbo);
      gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.TEXTURE_2D, depthTex, 0);
      var linesFbo = gl.createFramebuffer();
      gl.bindFramebuffer(gl.FRAMEBUFFER, linesFbo);
      gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.RENDERBUFFER, color);
      var resolve = gl.createRenderbuffer();
      gl.bindRenderbuffer(gl.RENDERBUFFER, resolve);
      gl.renderbufferStorage(gl.RENDERBUFFER, gl.RGBA8, w, h);
      var resolveFbo = gl.createFramebuffer();
      gl.bindFramebuffer(gl.FRAMEBUFFER, resolveFbo);
      gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.RENDERBUFFER, resolve);
      gl.bindFramebuffer(gl.FRAMEBUFFER, null);
      targets = {w: w, h: h, samples: samples, color: color, depth: depth, fbo: fbo,
                 depthTex: depthTex, depthFbo: depthFbo, linesFbo: linesFbo,
                 resolve: resolve, resolveFbo: resolveFbo};
      return targets;
    }

    function rampTexture(mesh) {
      var lit, shadowRgb, useVertex = !!mesh.color, s = state.shadow;
      if (useVertex) {
        lit = [255, 255, 255]; shadowRgb = [1, 1, 1].map(function () { return roundHalfEven(255 * s); });
      } else {
        lit = state.toonColor;
        shadowRgb = lit.map(function (c) { return roundHalfEven(c * s); });
      }
      var key = lit.concat(shadowRgb).join(",");
      if (rampKey !== key) {
        if (ramp) gl.deleteTexture(ramp);
        ramp = gl.createTexture();
        gl.bindTexture(gl.TEXTURE_2D, ramp);
        gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
        // Stored shadow first: the texture coordinate is the light intensity.
        gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGB8, 2, 1, 0, gl.RGB, gl.UNSIGNED_BYTE,
                      new Uint8Array(shadowRgb.concat(lit)));
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
        rampKey = key;
      }
      return {tex: ramp, useVertex: useVertex};
    }

    // ---------------------------------------------------------- surface coordinates

    function surfaceShown(mesh) {
      return state.mode === "sketch" && state.surface && !!mesh.surface;
    }

    // The sketch program of group k's layer count (k < 0: not surface coordinates).
    function surfaceDefines(defines, mesh, k) {
      if (k < 0) return defines;
      var out = Object.assign({}, defines);
      out.SURFACE_UV = 1;
      out.MESH_UV = 0;
      out.SURFACE_LAYERS = mesh.surface.groups[k][0];
      out.SURFACE_QUALITY = surfaceQuality ? 1 : 0;
      out.SURFACE_ANISOTROPIC = surfaceQuality && anisoExt ? 1 : 0;
      return out;
    }

    var gpuSurface = null;
    function uploadSurface(m) {
      var sf = m.surface;
      if (gpuSurface && gpuSurface.surface === sf) return gpuSurface;
      if (gpuSurface) Object.keys(gpuSurface.buffers).forEach(function (k) {
        gl.deleteBuffer(gpuSurface.buffers[k]);
      });
      var colors = unitColors(sf.color);
      var buffers = {in_position: buffer(gl.ARRAY_BUFFER, sf.position),
                     in_normal: buffer(gl.ARRAY_BUFFER, sf.normal),
                     in_uv0: buffer(gl.ARRAY_BUFFER, sf.uv0), in_uv1: buffer(gl.ARRAY_BUFFER, sf.uv1),
                     in_uv2: buffer(gl.ARRAY_BUFFER, sf.uv2),
                     in_distance: buffer(gl.ARRAY_BUFFER, sf.distance),
                     index: buffer(gl.ELEMENT_ARRAY_BUFFER, sf.index)};
      if (colors) buffers.in_color = buffer(gl.ARRAY_BUFFER, colors);
      gpuSurface = {surface: sf, id: Math.random(), buffers: buffers, vaos: {},
                    type: sf.indexType === "u16" ? gl.UNSIGNED_SHORT : gl.UNSIGNED_INT,
                    bytes: sf.indexType === "u16" ? 2 : 4};
      return gpuSurface;
    }

    function surfaceVao(info, gs) {
      var key = gs.id;
      if (info.surfaceVao && info.surfaceId === key) return info.surfaceVao;
      if (info.surfaceVao) gl.deleteVertexArray(info.surfaceVao);
      var vao = gl.createVertexArray();
      gl.bindVertexArray(vao);
      [["in_position", 3], ["in_normal", 3], ["in_uv0", 2], ["in_uv1", 2], ["in_uv2", 2],
       ["in_distance", 3], ["in_color", 3], ["in_uv", 2]].forEach(function (a) {
        var loc = gl.getAttribLocation(info.prog, a[0]);
        if (loc < 0) return;
        var buf = gs.buffers[a[0]];
        if (buf) {
          gl.bindBuffer(gl.ARRAY_BUFFER, buf);
          gl.enableVertexAttribArray(loc);
          gl.vertexAttribPointer(loc, a[1], gl.FLOAT, false, 0, 0);
        } else {  // what the previewer uploads for a mesh without it
          gl.disableVertexAttribArray(loc);
          if (a[1] === 3) gl.vertexAttrib3f(loc, 1, 1, 1);
          else gl.vertexAttrib2f(loc, 0, 0);
        }
      });
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, gs.buffers.index);
      gl.bindVertexArray(null);
      info.surfaceVao = vao; info.surfaceId = key;
      return vao;
    }

    // Every uniform of one program set on another (the layer-count programs of a
    // frame share all their values; the first one was set by draw()).
    function copyUniforms(from, to) {
      var n = gl.getProgramParameter(from.prog, gl.ACTIVE_UNIFORMS);
      gl.useProgram(to.prog);
      for (var i = 0; i < n; i++) {
        var u = gl.getActiveUniform(from.prog, i), base = u.name.replace(/\[0\]$/, "");
        for (var e = 0; e < u.size; e++) {
          var name = u.size > 1 ? base + "[" + e + "]" : u.name;
          var src = gl.getUniformLocation(from.prog, name), dst = gl.getUniformLocation(to.prog, name);
          if (!src || !dst) continue;
          var v = gl.getUniform(from.prog, src);
          switch (u.type) {
            case gl.FLOAT: gl.uniform1f(dst, v); break;
            case gl.FLOAT_VEC2: gl.uniform2fv(dst, v); break;
            case gl.FLOAT_VEC3: gl.uniform3fv(dst, v); break;
            case gl.FLOAT_VEC4: gl.uniform4fv(dst, v); break;
            case gl.FLOAT_MAT3: gl.uniformMatrix3fv(dst, false, v); break;
            case gl.FLOAT_MAT4: gl.uniformMatrix4fv(dst, false, v); break;
            default: gl.uniform1i(dst, v);  // int, bool, samplers (their texture units)
          }
        }
      }
    }

    // Pixels per model unit at the model's centre, facing the viewer, at zoom 1.
    function pixelsPerUnit(w, h) {
      return 0.5 * h / Math.tan(FOV_Y_DEG * RAD / 2) / cameraDistance(w, h, 1);
    }

    // Scene._surface_uniforms: TAM tiles per model unit (the model's diameter is 2),
    // one texel about one pixel at zoom 1 in this canvas (mapping.default_tiles: the
    // record's tiles are for data.surface_tiles_frame), and the pack's first hatch
    // angle; the layers' handover width.
    function surfaceUniforms(info, rec, w, h) {
      var u = info.uniforms, a = (rec.hatch_angle || 0) * RAD;
      var ref = data.surface_tiles_frame || [1024, 768];
      var tiles = rec.surface_tiles * pixelsPerUnit(w, h) / pixelsPerUnit(ref[0], ref[1]);
      if (u.u_uv_scale) gl.uniform1f(u.u_uv_scale, 0.5 * tiles);
      if (u.u_hatch_axis) gl.uniform2f(u.u_hatch_axis, Math.cos(a), Math.sin(a));
      if (u.u_border_soft) gl.uniform1f(u.u_border_soft, data.border_soft);
      if (u.u_stroke_across) gl.uniform2f(u.u_stroke_across, Math.sin(a), Math.cos(a));
      if (u.u_max_anisotropy) gl.uniform1f(u.u_max_anisotropy, data.surface_max_anisotropy || 4);
      if (u.u_anisotropy) gl.uniform1f(u.u_anisotropy, surfaceAnisotropy);
    }

    // SurfaceDraw.render: each face once, one draw call per layer count with that
    // count's program; back faces of closed meshes culled, as the previewer does.
    function drawSurface(first, pack, mesh, threshold) {
      var gs = uploadSurface(mesh), rec = data.packs[state.pack];
      var base = sketchDefines(pack, mesh, false, threshold);
      if (mesh.closed) { gl.enable(gl.CULL_FACE); gl.cullFace(gl.BACK); gl.frontFace(gl.CCW); }
      surfaceUniforms(first, rec, targets.w, targets.h);
      mesh.surface.groups.forEach(function (group, k) {
        var info = k === 0 ? first : compile("sketch", surfaceDefines(base, mesh, k));
        if (info !== first) copyUniforms(first, info);
        gl.useProgram(info.prog);
        gl.bindVertexArray(surfaceVao(info, gs));
        gl.drawElements(gl.TRIANGLES, group[2], gs.type, group[1] * gs.bytes);
      });
      gl.bindVertexArray(null);
      gl.disable(gl.CULL_FACE);
    }

    function sketchDefines(pack, mesh, meshUV, threshold) {
      return {TAM_TONES: pack.tones, PER_PIXEL: state.perPixel ? 1 : 0, MESH_UV: meshUV ? 1 : 0,
              TONE_THRESHOLD: threshold ? 1 : 0,
              // Scene._modulation: the mesh's colours darken the tone (no base textures here).
              MODULATE: state.textureTone && mesh.color ? 1 : 0, SURFACE_UV: 0,
              // Back-side tones only for meshes whose back faces can show.
              TWO_SIDED: mesh.closed ? 0 : 1};
    }

    function toneMap(measured) {
      var out = new Float32Array(measured.length), top = 0;
      for (var t = 0; t < measured.length; t++) {
        top = Math.max(top, Math.min(1, Math.max(0, measured[t])));
        out[t] = top;
      }
      return out;
    }

    function unit(rgb) { return [rgb[0] / 255, rgb[1] / 255, rgb[2] / 255]; }

    function draw() {
      pending = false;
      var dpr = window.devicePixelRatio || 1;
      var w = Math.max(1, Math.round(canvas.clientWidth * dpr));
      var h = Math.max(1, Math.round(canvas.clientHeight * dpr));
      if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
      var mesh = meshAt(state.model), pack = packTextures[state.pack];
      if (state.mode === "sketch" && !pack) { requestPack(); return; }
      // Two packs side by side (tamgen author): the same model, view and light in each half.
      var compare = state.compare === null || state.compare === undefined ||
        !data.packs[state.compare] ? null : state.compare;
      var other = compare === null ? null : packTextures[compare];
      if (compare !== null && state.mode === "sketch" && !other) { requestPack(compare); return; }
      var threshold;
      if (compare === null) {
        threshold = drawView(mesh, pack, w, h, 0, dpr);
      } else {
        var half = Math.max(1, Math.floor(w / 2)), paper = unit(state.paper);
        gl.bindFramebuffer(gl.FRAMEBUFFER, null);
        gl.clearColor(paper[0], paper[1], paper[2], 1);
        gl.clear(gl.COLOR_BUFFER_BIT);
        threshold = drawView(mesh, pack, half, h, 0, dpr);
        drawView(mesh, other, half, h, w - half, dpr);
      }
      api.glError = gl.getError();
      api.frames++;
      api.drawn = {model: state.model, pack: state.pack, mode: state.mode, compare: compare,
                   uv: surfaceShown(mesh) ? "surface" : state.meshUV && mesh.uv ? "mesh" : "screen",
                   tone: state.mode === "sketch" ? (threshold ? "threshold" : "blend") : null};
      if (api.firstFrameMs === null) {
        var px = new Uint8Array(4);
        gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);  // wait for the GPU
        api.firstFrameMs = api.timings.frame = performance.now();
        setTimeout(api.warmUp, 0);
      }
      api.ready = true;
      if (api.onFrame) api.onFrame(api.frames);
    }

    // One view of the model with one pack into the canvas's columns x0 .. x0 + w;
    // returns whether it was drawn with the threshold map.
    function drawView(mesh, pack, w, h, x0, dpr) {
      var t = ensureTargets(w, h), g = uploadMesh(mesh);
      var view = viewSetup(w, h, state.rotate[0], state.rotate[1], state.zoom);
      var paper = unit(state.paper);
      gl.bindFramebuffer(gl.FRAMEBUFFER, t.fbo);
      gl.viewport(0, 0, w, h);
      gl.clearColor(paper[0], paper[1], paper[2], 1);
      gl.clearDepth(1);
      gl.enable(gl.DEPTH_TEST);
      gl.disable(gl.CULL_FACE); gl.disable(gl.BLEND);
      gl.depthMask(true);
      gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);

      var info, u;
      var surface = surfaceShown(mesh);
      var meshUV = state.meshUV && !!mesh.uv && !surface;
      var threshold = state.tone === "threshold" && !!pack && !!pack.thresholds;
      if (state.mode === "sketch") {
        info = compile("sketch", surfaceDefines(sketchDefines(pack, mesh, meshUV, threshold),
                                                mesh, surface ? 0 : -1));
      } else {
        info = compile("toon", {PER_PIXEL: state.perPixel ? 1 : 0});
      }
      gl.useProgram(info.prog);
      u = info.uniforms;
      if (u.u_mv) gl.uniformMatrix4fv(u.u_mv, false, view.mv);
      if (u.u_proj) gl.uniformMatrix4fv(u.u_proj, false, view.proj);
      if (u.u_normal_matrix) gl.uniformMatrix3fv(u.u_normal_matrix, false, view.normal);
      if (u.u_light) gl.uniform3fv(u.u_light, lightDirection(state.light[0], state.light[1]));
      if (u.u_ambient) gl.uniform1f(u.u_ambient, state.ambient);
      if (state.mode === "sketch") {
        // Scene.depth_scale: screen-space hatching shrinks with distance, never grows.
        var screen = !meshUV && !surface;
        var scale = state.strokeScale * (screen ? Math.min(1, state.zoom) : 1);
        // Scene._tam_filter: at scale >= 1 GL samples level 0 everywhere anyway.
        var minFilter = (screen && scale >= 1) ? gl.LINEAR : gl.LINEAR_MIPMAP_LINEAR;
        // The surface quality setting (SketchMaterial.draw): the threshold map on surface
        // coordinates is read at the nearest level (speed) or trilinearly (quality; the
        // blend tone's textures always), anisotropically where the GPU offers it.
        var surfaceThreshold = surface && threshold;
        if (surfaceThreshold && !surfaceQuality) minFilter = gl.LINEAR_MIPMAP_NEAREST;
        var units = [], target = threshold ? gl.TEXTURE_2D_ARRAY : gl.TEXTURE_2D;
        (threshold ? [pack.thresholds] : pack.textures).forEach(function (tex, k) {
          gl.activeTexture(gl.TEXTURE0 + k);
          gl.bindTexture(target, tex);
          gl.texParameteri(target, gl.TEXTURE_MIN_FILTER, minFilter);
          if (anisoExt) {
            gl.texParameterf(target, anisoExt.TEXTURE_MAX_ANISOTROPY_EXT,
                             surface ? surfaceAnisotropy : 1);
          }
          units.push(k);
        });
        if (u.u_tam) gl.uniform1iv(u.u_tam, units);
        if (u.u_thresholds) gl.uniform1i(u.u_thresholds, 0);
        if (u.u_tam_max_level) gl.uniform1f(u.u_tam_max_level, pack.levels - 1);
        // tamgen/tone_map.py: the measured tones, made non-decreasing.
        if (u.u_tam_tones) gl.uniform1fv(u.u_tam_tones, toneMap(pack.measured));
        if (u.u_tam_contrast) gl.uniform1f(u.u_tam_contrast, state.contrast);
        if (u.u_tile_px) gl.uniform1f(u.u_tile_px, pack.tile * scale * dpr);
        if (u.u_uv_origin) gl.uniform2f(u.u_uv_origin, 0.5 * w, 0.5 * h);
        if (u.u_uv_repeat) gl.uniform1f(u.u_uv_repeat, state.uvRepeat);
        if (u.u_paper) gl.uniform3fv(u.u_paper, paper);
        if (u.u_ink) gl.uniform3fv(u.u_ink, unit(state.ink));
      } else {
        var r = rampTexture(mesh);
        gl.activeTexture(gl.TEXTURE10);
        gl.bindTexture(gl.TEXTURE_2D, r.tex);
        if (u.u_ramp) gl.uniform1i(u.u_ramp, 10);
        if (u.u_bands) gl.uniform1i(u.u_bands, 2);
        if (u.u_threshold) gl.uniform1f(u.u_threshold, state.threshold);
        if (u.u_use_vertex_color) gl.uniform1f(u.u_use_vertex_color, r.useVertex ? 1 : 0);
      }
      if (surface) drawSurface(info, pack, mesh, threshold);
      else {
        gl.bindVertexArray(meshVao(info, g));
        gl.drawElements(gl.TRIANGLES, g.count, g.type, 0);
        gl.bindVertexArray(null);
      }

      var lines = 0;
      if (api.frames === 0) api.timings.mesh = performance.now();
      if (state.silhouettes) lines = drawLines(mesh, view, t, dpr);
      if (api.frames === 0) api.timings.lines = performance.now();
      api.lastLineCount = lines;

      // Resolve into a single-sampled buffer of the same format first: a
      // multisampled blit may not convert formats, and the canvas's may differ.
      gl.bindFramebuffer(gl.READ_FRAMEBUFFER, t.fbo);
      gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, t.resolveFbo);
      gl.blitFramebuffer(0, 0, w, h, 0, 0, w, h, gl.COLOR_BUFFER_BIT, gl.NEAREST);
      gl.bindFramebuffer(gl.READ_FRAMEBUFFER, t.resolveFbo);
      gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, null);
      gl.blitFramebuffer(0, 0, w, h, x0, 0, x0 + w, h, gl.COLOR_BUFFER_BIT, gl.NEAREST);
      gl.bindFramebuffer(gl.FRAMEBUFFER, null);
      return threshold;
    }

    // The frame's resolved depth on the CPU, top row first (render/lines/chains.py cuts
    // the lines against it); all background where float colour buffers are
    // missing, leaving the hidden-line test to shaders/lines.frag alone.
    var floatTargets = gl.getExtension("EXT_color_buffer_float");
    function readDepth(t) {
      var n = t.w * t.h;
      if (!floatTargets) {
        if (!t.background) t.background = new Float32Array(n).fill(1);
        return t.background;
      }
      if (!t.depthCopy) {
        var tex = gl.createTexture();
        gl.bindTexture(gl.TEXTURE_2D, tex);
        gl.texStorage2D(gl.TEXTURE_2D, 1, gl.R32F, t.w, t.h);
        var fb = gl.createFramebuffer();
        gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
        gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, 0);
        // One float per pixel where the implementation reads R32F as RED (a quarter of
        // the bytes of the always-allowed RGBA).
        var red = gl.getParameter(gl.IMPLEMENTATION_COLOR_READ_FORMAT) === gl.RED &&
          gl.getParameter(gl.IMPLEMENTATION_COLOR_READ_TYPE) === gl.FLOAT;
        t.depthCopy = {tex: tex, fbo: fb, vao: gl.createVertexArray(), red: red,
                       rgba: new Float32Array((red ? 1 : 4) * n), depth: new Float32Array(n)};
      }
      var c = t.depthCopy, info = compile("depth_copy", {});
      gl.bindFramebuffer(gl.FRAMEBUFFER, c.fbo);
      gl.disable(gl.DEPTH_TEST);
      gl.useProgram(info.prog);
      gl.activeTexture(gl.TEXTURE11);
      gl.bindTexture(gl.TEXTURE_2D, t.depthTex);
      gl.uniform1i(info.uniforms.u_depth, 11);
      gl.bindVertexArray(c.vao);
      gl.drawArrays(gl.TRIANGLES, 0, 3);
      gl.bindVertexArray(null);
      var stride = c.red ? 1 : 4;
      gl.readPixels(0, 0, t.w, t.h, c.red ? gl.RED : gl.RGBA, gl.FLOAT, c.rgba);
      for (var y = 0; y < t.h; y++) {
        var src = stride * (t.h - 1 - y) * t.w, dst = y * t.w;
        for (var x = 0; x < t.w; x++) c.depth[dst + x] = c.rgba[src + stride * x];
      }
      return c.depth;
    }

    function drawLines(mesh, view, t, dpr) {
      var et = mesh.edges, pairs = silhouetteEdges(et, view.eye);
      if (!pairs.length) return 0;
      // Resolve the mesh's depth for the hidden-line test.
      gl.bindFramebuffer(gl.READ_FRAMEBUFFER, t.fbo);
      gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, t.depthFbo);
      gl.blitFramebuffer(0, 0, t.w, t.h, 0, 0, t.w, t.h, gl.DEPTH_BUFFER_BIT, gl.NEAREST);
      var width = state.lineWidth * dpr;
      if (api.frames === 0) api.timings.depth0 = performance.now();
      var depthCpu = readDepth(t);
      if (api.frames === 0) api.timings.depth = performance.now();
      var runs = TamChains.frameRuns(et.points, pairs, view.mv, view.proj, depthCpu,
                                     t.w, t.h, width);
      api.lastRuns = runs.length;
      api.depthReadRed = t.depthCopy ? t.depthCopy.red : null;
      if (api.frames === 0) api.timings.chains = performance.now();
      var inst = TamChains.glInstances(runs, t.h);
      if (!inst.count) return pairs.length / 2;
      var info = compile("lines", {}), u = info.uniforms;
      if (!lineGpu) {
        lineGpu = {corners: gl.createBuffer(), inst: gl.createBuffer(), vao: gl.createVertexArray()};
        gl.bindVertexArray(lineGpu.vao);
        gl.bindBuffer(gl.ARRAY_BUFFER, lineGpu.corners);
        gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([0, -1, 0, 1, 1, -1, 1, 1]), gl.STATIC_DRAW);
        var lc = gl.getAttribLocation(info.prog, "in_corner");
        gl.enableVertexAttribArray(lc);
        gl.vertexAttribPointer(lc, 2, gl.FLOAT, false, 0, 0);
        gl.bindBuffer(gl.ARRAY_BUFFER, lineGpu.inst);
        ["in_prev", "in_p0", "in_p1", "in_next"].forEach(function (name, j) {
          var loc = gl.getAttribLocation(info.prog, name);
          gl.enableVertexAttribArray(loc);
          gl.vertexAttribPointer(loc, 4, gl.FLOAT, false, 64, 16 * j);
          gl.vertexAttribDivisor(loc, 1);
        });
        gl.bindVertexArray(null);
      }
      gl.bindBuffer(gl.ARRAY_BUFFER, lineGpu.inst);
      gl.bufferData(gl.ARRAY_BUFFER, inst.data, gl.DYNAMIC_DRAW);
      gl.bindFramebuffer(gl.FRAMEBUFFER, t.linesFbo);
      gl.viewport(0, 0, t.w, t.h);
      gl.disable(gl.DEPTH_TEST);  // the hidden-line test is in the shader
      gl.useProgram(info.prog);
      gl.activeTexture(gl.TEXTURE11);
      gl.bindTexture(gl.TEXTURE_2D, t.depthTex);
      if (u.u_depth) gl.uniform1i(u.u_depth, 11);
      gl.uniform2f(u.u_viewport, t.w, t.h);
      gl.uniform1f(u.u_half_width, width / 2);
      if (u.u_ref_depth) gl.uniform1f(u.u_ref_depth, cameraDistance(t.w, t.h, 1));
      if (u.u_depth_scale) gl.uniform1f(u.u_depth_scale, 0);
      if (u.u_line_color) gl.uniform3fv(u.u_line_color, unit(state.lineColor));
      gl.bindVertexArray(lineGpu.vao);
      gl.drawArraysInstanced(gl.TRIANGLE_STRIP, 0, 4, inst.count);
      gl.bindVertexArray(null);
      return pairs.length / 2;
    }

    function fail(err) {
      showMessage("The viewer stopped: " + (err && err.message ? err.message : err));
      console.error(err);
    }

    function safeDraw() {
      try { draw(); } catch (err) { fail(err); }
    }

    function requestPack(which) {
      var i = which === undefined ? state.pack : which;
      if (packLoading === i) return;
      packLoading = i;
      loadPack(i).then(function () { packLoading = null; redraw(); }, fail);
    }

    function redraw() {
      if (api.error) return;
      if (!pending) { pending = true; requestAnimationFrame(safeDraw); }
      syncPanel();
    }
    api.redraw = redraw;
    api.set = function (changes) {
      Object.keys(changes).forEach(function (k) { state[k] = changes[k]; });
      redraw();
    };
    // Read back one level of a pack texture (numpy row order: PNG's first row first).
    api.readLevel = function (packIndex, k, level) {
      return loadPack(packIndex).then(function (p) {
        var size = data.packs[packIndex].sizes[level], px = readTexture(p.textures[k], level, size);
        var out = [];
        for (var y = size - 1; y >= 0; y--)
          for (var x = 0; x < size; x++)
            for (var c = 0; c < 3; c++) out.push(px[4 * (y * size + x) + c]);
        return out;
      });
    };

    // ------------------------------------------------------------ live content
    // tamgen author hands the page new packs and meshes while it is open.  A live
    // pack record carries its levels as raw arrays instead of PNGs: rec.live.rgb[k][m]
    // (RGB bytes, rows bottom first) and rec.live.thresholds[m] (the threshold map's
    // spans, tamgen.threshold.ThresholdMap.spans: 16-bit, tones x rows x columns x
    // (start, end), rows bottom first) or null; rec.thresholds is truthy when the
    // threshold map is there.

    function uploadLivePack(i, rec) {
      var levels = rec.sizes.length;
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
      var textures = rec.live.rgb.map(function (lv) {
        var tex = gl.createTexture();
        gl.bindTexture(gl.TEXTURE_2D, tex);
        gl.texStorage2D(gl.TEXTURE_2D, levels, gl.RGB8, rec.sizes[0], rec.sizes[0]);
        for (var m = 0; m < levels; m++)
          gl.texSubImage2D(gl.TEXTURE_2D, m, 0, 0, rec.sizes[m], rec.sizes[m], gl.RGB,
                           gl.UNSIGNED_BYTE, lv[m]);
        mipChainSampling(levels);
        return tex;
      });
      var thresholds = rec.live.thresholds ? uploadThresholds(
        {tones: rec.tones, sizes: rec.sizes, spans: rec.live.thresholds, rgb: rec.live.rgb},
        textures, null) : null;
      packTextures[i] = {textures: textures, thresholds: thresholds, tones: rec.tones,
                         tile: rec.sizes[0], levels: levels, measured: rec.measured,
                         surface: rec.surface || null};
      return packTextures[i];
    }

    function releasePack(i) {
      var p = packTextures[i];
      if (!p) return;
      p.textures.forEach(function (tex) { gl.deleteTexture(tex); });
      if (p.thresholds) gl.deleteTexture(p.thresholds);
      delete packTextures[i];
    }

    // Put pack record ``rec`` in slot i (a new slot when i === data.packs.length).
    api.putPack = function (i, rec) {
      releasePack(i);
      data.packs[i] = rec;
      if (packLoading === i) packLoading = null;
      redraw();
    };
    // Wait for the GPU to finish what was drawn (one pixel read back); the time it did.
    api.sync = function () {
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
      return performance.now();
    };
    // Put mesh record ``rec`` (as tamgen export --format web writes it) in slot i.
    api.putMesh = function (i, rec) {
      data.meshes[i] = rec;
      decoded[i] = undefined;
      redraw();
    };

    canvas.addEventListener("webglcontextlost", function (e) {
      e.preventDefault();
      showMessage("The browser took WebGL away from this page (context lost); reload it.");
    });

    // ------------------------------------------------------------ panel and input

    var el = function (id) { return document.getElementById(id); };
    var modelSel = el("model"), packSel = el("pack"), lightPad = el("light");
    data.meshes.forEach(function (m, i) {
      modelSel.add(new Option(m.name + " (" + m.triangles + " triangles)", String(i)));
    });
    data.packs.forEach(function (p, i) {
      packSel.add(new Option(p.name + " (" + p.tones + " tones)", String(i)));
    });
    modelSel.disabled = data.meshes.length < 2;
    packSel.disabled = data.packs.length < 2;
    if (!state.ui) el("panel").className = "hidden";

    function syncPanel() {
      modelSel.value = String(state.model);
      packSel.value = String(state.pack);
      document.querySelectorAll("input[name=mode]").forEach(function (r) {
        r.checked = r.value === state.mode;
      });
      // A pack whose tones do not nest has no threshold map: it is drawn with blend, and
      // the panel says so (blend selected, threshold unavailable and why).
      var nested = !!data.packs[state.pack].thresholds;
      document.querySelectorAll("input[name=tone]").forEach(function (r) {
        r.checked = r.value === (nested ? state.tone : "blend");
        r.disabled = r.value === "threshold" && !nested;
        r.parentNode.title = r.disabled ? "this pack's tones do not nest, so it has no " +
          "threshold map: regenerate it with tamgen generate" : "";
      });
      el("silhouettes").checked = state.silhouettes;
      el("perpixel").checked = state.perPixel;
      var hasUV = !!meshAt(state.model).uv;
      el("meshuv").disabled = !hasUV;
      el("meshuv").checked = state.meshUV && hasUV;
      el("meshuv-label").title = hasUV ? "" : "this mesh has no texture coordinates";
      syncSurfacePanel();
      drawLightPad();
    }

    function drawLightPad() {
      var c = lightPad.getContext("2d"), r = lightPad.width / 2 - 4, cx = lightPad.width / 2;
      var d = lightDirection(state.light[0], state.light[1]);
      c.clearRect(0, 0, lightPad.width, lightPad.height);
      var grad = c.createRadialGradient(cx + d[0] * r * 0.6, cx - d[1] * r * 0.6, 2, cx, cx, r);
      grad.addColorStop(0, "#fff"); grad.addColorStop(1, "#999");
      c.fillStyle = grad;
      c.beginPath(); c.arc(cx, cx, r, 0, 2 * Math.PI); c.fill();
      c.strokeStyle = "#555"; c.stroke();
      c.beginPath(); c.arc(cx + d[0] * r, cx - d[1] * r, 5, 0, 2 * Math.PI);
      c.fillStyle = "#f5c400";
      if (d[2] >= 0) c.fill();  // a hollow dot: the light is behind the model
      c.stroke();
    }

    function setLightFromPad(e) {
      var rect = lightPad.getBoundingClientRect(), r = rect.width / 2 - 4;
      var x = (e.clientX - rect.left - rect.width / 2) / r;
      var y = -(e.clientY - rect.top - rect.height / 2) / r;
      var len = Math.hypot(x, y);
      if (len > 1) { x /= len; y /= len; }
      var z = Math.sqrt(Math.max(0, 1 - x * x - y * y));
      state.light = [Math.atan2(x, z) / RAD, Math.asin(Math.max(-1, Math.min(1, y))) / RAD];
      redraw();
    }
    lightPad.addEventListener("pointerdown", function (e) {
      lightPad.setPointerCapture(e.pointerId); setLightFromPad(e);
    });
    lightPad.addEventListener("pointermove", function (e) {
      if (lightPad.hasPointerCapture(e.pointerId)) setLightFromPad(e);
    });

    function lightBy(dAz, dEl) {
      state.light = [state.light[0] + dAz, Math.max(-90, Math.min(90, state.light[1] + dEl))];
      redraw();
    }
    var drag = null;
    canvas.addEventListener("contextmenu", function (e) { e.preventDefault(); });
    canvas.addEventListener("pointerdown", function (e) {
      canvas.setPointerCapture(e.pointerId);
      drag = {x: e.clientX, y: e.clientY, light: e.button === 2 || e.shiftKey};
      canvas.classList.add("dragging");
    });
    canvas.addEventListener("pointermove", function (e) {
      if (!drag) return;
      var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      drag.x = e.clientX; drag.y = e.clientY;
      if (drag.light) {
        lightBy(dx * DRAG_DEG_PER_PX, -dy * DRAG_DEG_PER_PX);
      } else {
        state.rotate = [state.rotate[0] + dx * DRAG_DEG_PER_PX,
                        Math.max(-90, Math.min(90, state.rotate[1] + dy * DRAG_DEG_PER_PX))];
        redraw();
      }
    });
    function endDrag() { drag = null; canvas.classList.remove("dragging"); }
    canvas.addEventListener("pointerup", endDrag);
    canvas.addEventListener("pointercancel", endDrag);
    canvas.addEventListener("wheel", function (e) {
      e.preventDefault();
      var step = Math.max(-3, Math.min(3, -e.deltaY / 100));
      state.zoom = Math.max(0.05, Math.min(50, state.zoom * Math.pow(1.1, step)));
      redraw();
    }, {passive: false});

    function cycle(key, n) { state[key] = (state[key] + 1) % n; redraw(); }
    function reset() {
      state.light = state.initial.light.slice(); state.rotate = state.initial.rotate.slice();
      state.zoom = state.initial.zoom; redraw();
    }
    window.addEventListener("keydown", function (e) {
      if (e.ctrlKey || e.metaKey || e.altKey) return;
      // A page around the viewer may keep keys for its own controls (tamgen author).
      if (e.target && e.target.closest && e.target.closest("[data-own-keys]")) return;
      var tag = e.target && e.target.tagName;
      if (tag === "INPUT" || tag === "SELECT" || tag === "TEXTAREA") {
        if (e.key.length === 1 && e.target.type !== "checkbox" && e.target.type !== "radio") return;
      }
      var k = e.key.length === 1 ? e.key.toLowerCase() : e.key, handled = true;
      if (k === "ArrowLeft") lightBy(-KEY_STEP_DEG, 0);
      else if (k === "ArrowRight") lightBy(KEY_STEP_DEG, 0);
      else if (k === "ArrowUp") lightBy(0, KEY_STEP_DEG);
      else if (k === "ArrowDown") lightBy(0, -KEY_STEP_DEG);
      else if (k === "t") { state.mode = state.mode === "sketch" ? "toon" : "sketch"; redraw(); }
      else if (k === "s") { state.silhouettes = !state.silhouettes; redraw(); }
      else if (k === "h") {  // as in `tamgen view`
        state.tone = state.tone === "threshold" ? "blend" : "threshold"; redraw();
      }
      else if (k === "l") { state.perPixel = !state.perPixel; redraw(); }
      else if (k === "u") { state.surface = !state.surface; redraw(); }  // as in `tamgen view`
      else if (k === "p") cycle("pack", data.packs.length);
      else if (k === "m") cycle("model", data.meshes.length);
      else if (k === "+" || k === "=") { state.zoom = Math.min(50, state.zoom * 1.1); redraw(); }
      else if (k === "-") { state.zoom = Math.max(0.05, state.zoom / 1.1); redraw(); }
      else if (k === "r") reset();
      else if (k === "i") el("panel").classList.toggle("hidden");
      else handled = false;
      if (handled) e.preventDefault();
    });
    modelSel.addEventListener("change", function () { state.model = Number(modelSel.value); redraw(); });
    packSel.addEventListener("change", function () { state.pack = Number(packSel.value); redraw(); });
    document.querySelectorAll("input[name=mode]").forEach(function (r) {
      r.addEventListener("change", function () { if (r.checked) { state.mode = r.value; redraw(); } });
    });
    document.querySelectorAll("input[name=tone]").forEach(function (r) {
      r.addEventListener("change", function () { if (r.checked) { state.tone = r.value; redraw(); } });
    });
    el("silhouettes").addEventListener("change", function (e) { state.silhouettes = e.target.checked; redraw(); });
    el("perpixel").addEventListener("change", function (e) { state.perPixel = e.target.checked; redraw(); });
    el("meshuv").addEventListener("change", function (e) { state.meshUV = e.target.checked; redraw(); });
    document.querySelectorAll("input[name=uv]").forEach(function (r) {
      r.addEventListener("change", function () {
        if (r.checked) { state.surface = r.value === "surface"; redraw(); }
      });
    });

    function syncSurfacePanel() {
      var has = !!meshAt(state.model).surface;
      document.querySelectorAll("input[name=uv]").forEach(function (r) {
        r.checked = (r.value === "surface") === (state.surface && has);
        if (r.value === "surface") r.disabled = !has;
      });
      var label = el("surface-label");
      if (label) label.title = has ? "" : "export with --uv surface to carry surface coordinates";
    }
    el("reset").addEventListener("click", reset);
    window.addEventListener("resize", redraw);

    // After the first frame, compile the programs it did not need, so that a
    // shader problem shows at once rather than on the first click.
    api.warmUp = function () {
      try {
        compile("toon", {PER_PIXEL: 0});
        compile("lines", {});
        data.packs.forEach(function (p, i) {
          var m = meshAt(state.model);
          compile("sketch", sketchDefines(p, m, false, false));
          if (p.thresholds) compile("sketch", sketchDefines(p, m, false, true));
        });
      } catch (err) { fail(err); }
      api.warm = true;
    };
    requestPack();
    redraw();
  }

  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start);
  else start();
})();
