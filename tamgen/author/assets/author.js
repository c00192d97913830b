// tamgen author: every generator parameter as a control, the pack regenerated on
// every change and drawn on a model by the web export's own viewer (viewer.js).
//
// The server checks every value with `tamgen generate`'s own parser, so a
// mistake shows the command line's message; the page only lays the controls
// out and sends their values.  Packs arrive as raw texture levels
// (tamgen/author/records.py) and go to the viewer through tamViewer.putPack.
(function () {
  "use strict";

  var author = window.tamAuthor = {
    ready: false, error: null, generations: 0, shown: null, figures: null, plotted: null,
    history: [], at: -1, messages: []
  };
  var schema = null, values = {}, preset = "pencil", stroke = null, meshes = [];
  var seq = 0, pendingTimer = null, progressTimer = null, busy = 0;
  var el = function (id) { return document.getElementById(id); };

  function api(path, options) {
    return fetch(path, options).then(function (r) {
      var kind = r.headers.get("Content-Type") || "";
      if (kind.indexOf("application/json") === 0) {
        return r.json().then(function (v) {
          if (!r.ok) { var e = new Error(v.error || ("HTTP " + r.status)); e.field = v.field; throw e; }
          return v;
        });
      }
      if (!r.ok) throw new Error("HTTP " + r.status);
      return r.arrayBuffer();
    });
  }
  function post(path, body) {
    return api(path, {method: "POST", headers: {"Content-Type": "application/json"},
                      body: JSON.stringify(body)});
  }

  function status(text) { el("status").textContent = text; }
  function showError(text, field) {
    el("error").textContent = text || "";
    author.error = text || null;
    document.querySelectorAll(".field-error").forEach(function (n) { n.remove(); });
    document.querySelectorAll(".bad").forEach(function (n) { n.classList.remove("bad"); });
    if (text && field) {
      var box = document.querySelector("[data-field='" + field + "']");
      if (box) {
        var note = document.createElement("div");
        note.className = "field-error"; note.textContent = text;
        box.appendChild(note);
        box.querySelectorAll("input, select").forEach(function (n) { n.classList.add("bad"); });
      }
    }
  }
  function outMessage(text, bad) {
    var box = el("out-message");
    box.textContent = text; box.className = bad ? "bad" : "";
    author.messages.push(text);
  }

  // ---------------------------------------------------------------- controls

  function fmt(v) { return v === null || v === undefined ? "" : String(v); }

  function numberBox(name, c, value, onChange) {
    var box = document.createElement("input");
    box.type = "number"; box.value = fmt(value); box.step = c.step || "any";
    if (c.min !== null) box.min = c.min;
    if (c.max !== null) box.max = c.max;
    box.setAttribute("aria-label", name);
    box.addEventListener("change", function () { onChange(box.value); });
    return box;
  }

  function buildControls() {
    var root = el("groups");
    root.textContent = "";
    schema.groups.forEach(function (g) {
      var sec = document.createElement("section");
      sec.className = "group";
      var h = document.createElement("h2"); h.textContent = g.title; sec.appendChild(h);
      g.controls.forEach(function (c) { sec.appendChild(control(c)); });
      root.appendChild(sec);
    });
  }

  function control(c) {
    var box = document.createElement("div");
    box.className = "control"; box.dataset.field = c.name;
    var label = document.createElement("label"); label.textContent = c.label;
    label.htmlFor = "c-" + c.name;
    box.appendChild(label);
    var v = values[c.name];
    if (c.kind === "int" || c.kind === "float") {
      var slider = document.createElement("input");
      slider.type = "range"; slider.id = "c-" + c.name;
      slider.min = c.min === null ? 0 : c.min;
      slider.max = c.slider_max === null ? 1 : c.slider_max;
      slider.step = c.step;
      slider.value = v === null ? slider.min : v;
      var num = numberBox(c.name, c, v, function (text) {
        if (text === "" && c.name === "candidates_dark") set(c.name, null);
        else set(c.name, c.kind === "int" ? parseInt(text, 10) : Number(text));
      });
      slider.addEventListener("input", function () {
        num.value = slider.value;
        set(c.name, c.kind === "int" ? parseInt(slider.value, 10) : Number(slider.value), true);
      });
      slider.addEventListener("change", function () {
        set(c.name, c.kind === "int" ? parseInt(slider.value, 10) : Number(slider.value));
      });
      box.appendChild(slider); box.appendChild(num);
      if (c.name === "width") { slider.dataset.width = "1"; num.dataset.width = "1"; }
    } else if (c.kind === "pair") {
      [0, 1].forEach(function (i) {
        var n = numberBox(c.name + " " + (i ? "high" : "low"), c, v[i], function (text) {
          var pair = values[c.name].slice();
          pair[i] = Number(text);
          set(c.name, pair);
        });
        if (i === 0) n.id = "c-" + c.name;
        box.appendChild(n);
      });
    } else if (c.kind === "pow2" || c.kind === "choice") {
      var sel = document.createElement("select");
      sel.id = "c-" + c.name;
      c.choices.forEach(function (x) { sel.add(new Option(String(x), String(x))); });
      sel.value = String(v);
      sel.addEventListener("change", function () {
        set(c.name, c.kind === "pow2" ? parseInt(sel.value, 10) : sel.value);
      });
      box.appendChild(sel);
      if (c.name === "style" && stroke) { sel.disabled = true; sel.title = "your stroke image"; }
    } else if (c.kind === "targets") {
      var t = document.createElement("input");
      t.id = "c-" + c.name; t.className = "wide"; t.placeholder = "evenly spaced (tones, tone range)";
      t.value = v ? v.join(",") : "";
      t.addEventListener("change", function () {
        var text = t.value.trim();
        if (!text) { set("targets", null); return; }
        var list = text.split(",").map(function (x) { return x.trim(); }).filter(Boolean);
        var nums = list.map(Number);
        set("targets", nums.every(isFinite) ? nums : list);
      });
      box.appendChild(t);
    } else if (c.kind === "hatching") {
      hatchingRows(box, v);
    }
    return box;
  }

  function hatchingRows(box, schedule) {
    var rows = document.createElement("div");
    box.appendChild(rows);
    function emit() {
      var out = [];
      rows.querySelectorAll(".hatch-row").forEach(function (r) {
        var from = parseInt(r.querySelector(".from").value, 10);
        var angles = r.querySelector(".angles").value.split(",").map(function (x) {
          return x.trim();
        }).filter(Boolean).map(Number);
        out.push({from_tone: isFinite(from) ? from : r.querySelector(".from").value,
                  angles: angles});
      });
      set("hatching", out);
    }
    function row(step) {
      var r = document.createElement("div");
      r.className = "hatch-row";
      var lab = document.createElement("span"); lab.textContent = "from tone";
      var from = document.createElement("input");
      from.type = "number"; from.min = 0; from.step = 1; from.className = "from";
      from.value = step.from_tone; from.setAttribute("aria-label", "from tone");
      var lab2 = document.createElement("span"); lab2.textContent = "angles °";
      var angles = document.createElement("input");
      angles.className = "angles"; angles.value = step.angles.join(", ");
      angles.setAttribute("aria-label", "angles");
      var del = document.createElement("button");
      del.type = "button"; del.textContent = "×"; del.title = "remove this step";
      del.addEventListener("click", function () { r.remove(); emit(); });
      from.addEventListener("change", emit); angles.addEventListener("change", emit);
      [lab, from, lab2, angles, del].forEach(function (n) { r.appendChild(n); });
      rows.appendChild(r);
    }
    schedule.forEach(row);
    var add = document.createElement("button");
    add.type = "button"; add.textContent = "+ cross-hatching step";
    add.addEventListener("click", function () {
      var last = schedule.length ? schedule[schedule.length - 1] : {from_tone: 0, angles: [45]};
      row({from_tone: last.from_tone + 1, angles: [last.angles[0] + 90]});
      emit();
    });
    box.appendChild(add);
  }

  function set(name, value, dragging) {
    values[name] = value;
    schedule(dragging ? 120 : 0);
  }

  function presetValues(name) { return JSON.parse(JSON.stringify(schema.presets[name].values)); }

  function state() {
    var v = {};
    Object.keys(values).forEach(function (k) {
      if (k === "stroke_image") return;
      if (k === "width" && stroke && el("width-auto").checked) return;
      if (k === "style" && stroke) return;
      v[k] = values[k];
    });
    return {preset: preset, seed: parseInt(el("seed").value, 10), values: v,
            stroke: stroke ? stroke.id : null};
  }

  function applyState(s) {
    preset = s.preset;
    el("preset").value = s.preset;
    el("seed").value = s.seed;
    values = presetValues(s.preset);
    Object.keys(s.values).forEach(function (k) { values[k] = s.values[k]; });
    stroke = s.stroke ? author.strokes[s.stroke] || null : null;
    el("width-auto").checked = !("width" in s.values) || !stroke;
    showStroke();
    buildControls();
  }

  // ---------------------------------------------------------------- generating

  function schedule(delay) {
    clearTimeout(pendingTimer);
    pendingTimer = setTimeout(function () { generate(state(), true); }, delay);
  }

  function parsePack(buf) {
    var n = new DataView(buf).getUint32(0, true);
    var head = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
    var base = 4 + n;
    var rgb = head.rgb.map(function (lv) {
      return lv.map(function (ol) { return new Uint8Array(buf, base + ol[0], ol[1]); });
    });
    var thr = head.thresholds ? head.thresholds.map(function (ol) {
      return new Uint16Array(buf, base + ol[0], ol[1] / 2);
    }) : null;
    return {head: head, rec: {name: head.name, tones: head.tones, sizes: head.sizes,
                              measured: head.measured, thresholds: !!thr,
                              surface_tiles: head.surface_tiles, hatch_angle: head.hatch_angle,
                              live: {rgb: rgb, thresholds: thr}}};
  }

  function fetchPack(s) {
    var body = JSON.parse(JSON.stringify(s));
    var p = el("preview").value;
    if (p) body.preview = parseInt(p, 10);
    return post("api/generate", body);
  }

  // Generate the pack of state s and show it; record it in the history when asked.
  function generate(s, record) {
    var mine = ++seq, started = performance.now();
    busy++;
    status("generating…");
    watchProgress();
    return fetchPack(s).then(function (reply) {
      if (reply && reply.cancelled) return null;
      if (mine !== seq) return null;  // a newer change is on its way
      var got = parsePack(reply);
      author.times = {sent: started, received: performance.now(), drawn: null};
      showError("");
      show(got, s);
      if (record) remember(s, got.head);
      var ms = Math.round(performance.now() - started);
      status((got.head.preview_of ? "preview at " + got.head.sizes[0] + " px of " +
              got.head.preview_of + " px, " : "") + "generated in " +
             got.head.seconds.toFixed(2) + " s, shown in " + (ms / 1000).toFixed(2) + " s");
      return got;
    }, function (err) {
      if (mine === seq) { showError(err.message, err.field); status("not generated: see below"); }
      return null;
    }).then(function (got) {
      busy--;
      if (!busy) stopProgress();
      return got;
    });
  }

  function watchProgress() {
    if (progressTimer) return;
    progressTimer = setInterval(function () {
      api("api/progress").then(function (p) {
        var bar = el("bar");
        if (p.running && p.seconds > 0.3) {
          bar.className = "shown";
          el("bar-fill").style.width = (100 * p.done / Math.max(1, p.total)).toFixed(1) + "%";
          status("generating… " + Math.round(100 * p.done / Math.max(1, p.total)) + "%");
        }
      }, function () {});
    }, 200);
  }
  function stopProgress() {
    clearInterval(progressTimer); progressTimer = null;
    el("bar").className = ""; el("bar-fill").style.width = "0";
  }

  function show(got, s) {
    var head = got.head;
    author.shown = head;
    author.generations++;
    if (stroke && el("width-auto").checked) {
      values.width = head.width;
      document.querySelectorAll("[data-width]").forEach(function (n) { n.value = head.width; });
    }
    document.querySelectorAll("[data-width]").forEach(function (n) {
      n.disabled = !!stroke && el("width-auto").checked;
    });
    var frames = window.tamViewer && tamViewer.frames;
    author.drawnKey = null;
    author.pendingKey = head.key;
    // The model first: the strip and inspect's figures once its frame is drawn, so
    // that neither the page nor the server works on them while the frame is made.
    author.afterFrame = function () { glance(got); };
    if (window.tamViewer && tamViewer.putPack) tamViewer.putPack(0, got.rec);
    else startViewer(got.rec);
    author.framesBefore = frames || 0;
    showCopies(head);
    el("summary").textContent = head.tones + " tones × " + head.sizes.length + " levels (" +
      head.sizes[0] + ".." + head.sizes[head.sizes.length - 1] + " px)";
  }

  function glance(got) {
    var head = got.head;
    if (author.shown !== head) return;
    drawStrip(got.rec);
    api("api/figures?key=" + encodeURIComponent(head.key)).then(function (f) {
      if (author.shown !== head) return;
      f.key = head.key;
      author.figures = f;
      drawPlot(f); drawFigures(f);
    }, function (err) { showError(err.message); });
  }

  // The command line and spec entry, with the name the Save box holds.
  function showCopies(head) {
    el("command").value = head.command.replace(/ -o mypack$/, " -o " + saveName());
    el("batch").value = head.batch.replace(/^name = "mypack"$/m, "name = " +
                                           JSON.stringify(saveName()));
  }

  // ---------------------------------------------------------------- history

  function remember(s, head) {
    var last = author.history[author.at];
    if (last && last.key === head.key) return;
    author.history.push({state: JSON.parse(JSON.stringify(s)), key: head.key,
                         command: head.command, label: describe(s)});
    author.at = author.history.length - 1;
    drawHistory();
  }
  function describe(s) {
    var keys = Object.keys(s.values).filter(function (k) {
      return JSON.stringify(s.values[k]) !== JSON.stringify(schema.presets[s.preset].values[k]);
    });
    return s.preset + " seed " + s.seed + (keys.length ? ": " + keys.map(function (k) {
      return k + "=" + JSON.stringify(s.values[k]);
    }).join(" ") : "") + (s.stroke ? " + stroke" : "");
  }
  function drawHistory() {
    var list = el("history"), cmp = el("compare"), chosen = cmp.value;
    list.textContent = "";
    while (cmp.options.length > 1) cmp.remove(1);
    author.history.forEach(function (h, i) {
      var li = document.createElement("li");
      li.textContent = h.label;
      if (i === author.at) li.className = "current";
      li.addEventListener("click", function () { go(i); });
      list.appendChild(li);
      cmp.add(new Option((i + 1) + ". " + h.label, String(i)));
    });
    cmp.value = chosen;
    el("undo").disabled = author.at <= 0;
    el("redo").disabled = author.at >= author.history.length - 1;
  }
  function go(i) {
    if (i < 0 || i >= author.history.length) return Promise.resolve(null);
    author.at = i;
    drawHistory();
    applyState(author.history[i].state);
    clearTimeout(pendingTimer);
    return generate(author.history[i].state, false);
  }
  author.undo = function () { return go(author.at - 1); };
  author.redo = function () { return go(author.at + 1); };
  author.compare = function (i) {
    el("compare").value = i === null ? "" : String(i);
    if (i === null || !author.history[i]) {
      tamViewer.set({compare: null});
      el("compare-labels").className = "";
      return Promise.resolve(null);
    }
    var h = author.history[i];
    return fetchPack(h.state).then(function (reply) {
      if (reply && reply.cancelled) return null;
      tamViewer.putPack(1, parsePack(reply).rec);
      tamViewer.set({compare: 1});
      el("label-left").textContent = "current";
      el("label-right").textContent = (i + 1) + ". " + h.label;
      el("compare-labels").className = "shown";
      return h.key;
    }, function (err) { showError(err.message); });
  };

  // ---------------------------------------------------------------- the pack at a glance

  function drawStrip(rec) {
    var cell = 40, gap = 2, c = el("strip"), n = rec.tones, levels = rec.sizes.length;
    c.width = n * (cell + gap) + gap; c.height = levels * (cell + gap) + gap;
    var ctx = c.getContext("2d");
    ctx.fillStyle = "#c8c8c8"; ctx.fillRect(0, 0, c.width, c.height);
    for (var t = 0; t < n; t++) {
      for (var m = 0; m < levels; m++) {
        var size = rec.sizes[m], src = rec.live.rgb[Math.floor(t / 3)][m], ch = t % 3;
        var img = ctx.createImageData(cell, cell);
        for (var y = 0; y < cell; y++) {
          // rows bottom first; the cell shows the tile's top-left corner, tiled when small
          var sy = size - 1 - (y % size);
          for (var x = 0; x < cell; x++) {
            var v = src[3 * (sy * size + (x % size)) + ch], o = 4 * (y * cell + x);
            img.data[o] = img.data[o + 1] = img.data[o + 2] = v; img.data[o + 3] = 255;
          }
        }
        ctx.putImageData(img, gap + t * (cell + gap), gap + m * (cell + gap));
      }
    }
  }

  var LEVEL_COLOURS = ["#1f4e9c", "#2f7fbf", "#3aa0a0", "#6ab04c", "#c0a030", "#d07030",
                       "#c04040", "#903070", "#606060", "#909090", "#b0b0b0", "#d0d0d0"];

  function drawPlot(f) {
    var c = el("plot"), ctx = c.getContext("2d"), W = c.width, H = c.height;
    var left = 34, right = 8, top = 8, bottom = 22, n = f.measured.length;
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
    function X(t) { return left + (n === 1 ? 0.5 : t / (n - 1)) * (W - left - right); }
    function Y(d) { return top + (1 - d) * (H - top - bottom); }
    ctx.strokeStyle = "#ddd"; ctx.fillStyle = "#666"; ctx.font = "10px sans-serif";
    for (var g = 0; g <= 4; g++) {
      ctx.beginPath(); ctx.moveTo(left, Y(g / 4)); ctx.lineTo(W - right, Y(g / 4)); ctx.stroke();
      ctx.fillText((g / 4).toFixed(2), 2, Y(g / 4) + 3);
    }
    for (var t = 0; t < n; t++) ctx.fillText(String(t), X(t) - 3, H - 8);
    ctx.fillText("tone", W - right - 24, H - 8);
    if (f.targets) {  // the targets with their tolerance band
      ctx.fillStyle = "rgba(0,0,0,0.08)";
      ctx.beginPath();
      f.targets.forEach(function (v, t) { ctx.lineTo(X(t), Y(v + f.tolerance)); });
      for (var k = n - 1; k >= 0; k--) ctx.lineTo(X(k), Y(f.targets[k] - f.tolerance));
      ctx.fill();
      ctx.strokeStyle = "#000"; ctx.setLineDash([4, 3]); ctx.beginPath();
      f.targets.forEach(function (v, t) { ctx.lineTo(X(t), Y(v)); });
      ctx.stroke(); ctx.setLineDash([]);
    }
    var levels = f.sizes.length;
    for (var m = 0; m < levels; m++) {
      ctx.strokeStyle = ctx.fillStyle = LEVEL_COLOURS[m % LEVEL_COLOURS.length];
      ctx.beginPath();
      for (var tt = 0; tt < n; tt++) ctx.lineTo(X(tt), Y(f.measured[tt][m]));
      ctx.stroke();
      for (var q = 0; q < n; q++) {
        var off = f.targets && Math.abs(f.measured[q][m] - f.targets[q]) > f.tolerance;
        ctx.beginPath(); ctx.arc(X(q), Y(f.measured[q][m]), off ? 4 : 2, 0, 2 * Math.PI);
        ctx.fill();
      }
    }
    // the legend: level sizes
    for (var mm = 0; mm < levels; mm++) {
      ctx.fillStyle = LEVEL_COLOURS[mm % LEVEL_COLOURS.length];
      ctx.fillText(f.sizes[mm] + "", left + 4 + mm * 30, top + 10);
    }
    author.plotted = {targets: f.targets, measured: f.measured};
  }

  function drawFigures(f) {
    var box = el("figures");
    box.textContent = "";
    var table = document.createElement("table"), head = table.insertRow();
    ["tone", "target"].concat(f.sizes.map(function (s) { return s + " px"; }),
                              ["seam", "even"]).forEach(function (t) {
      var th = document.createElement("th"); th.textContent = t; head.appendChild(th);
    });
    f.measured.forEach(function (row, t) {
      var tr = table.insertRow();
      tr.insertCell().textContent = t;
      tr.insertCell().textContent = f.targets ? f.targets[t].toFixed(3) : "–";
      row.forEach(function (v) {
        var td = tr.insertCell();
        td.textContent = v.toFixed(3);
        if (f.targets && Math.abs(v - f.targets[t]) > f.tolerance) td.className = "off";
      });
      var seam = Math.max.apply(null, f.judged_levels.map(function (m) { return f.seams[t][m]; }));
      tr.insertCell().textContent = seam.toFixed(2);
      tr.insertCell().textContent = f.evenness[t].toFixed(3);
    });
    box.appendChild(table);
    var line = document.createElement("div");
    line.textContent = "worst tone error " + (f.worst_error === null ? "–" : f.worst_error.toFixed(3)) +
      " (tolerance " + f.tolerance + "); worst seam " + f.worst_seam.toFixed(2) + " (limit " +
      f.seam_limit + "); evenness " + f.evenness_mean.toFixed(3) + " (goal " + f.evenness_goal + ")";
    box.appendChild(line);
    var list = el("warnings");
    list.textContent = "";
    f.warnings.slice(0, 8).forEach(function (w) {
      var li = document.createElement("li"); li.textContent = w; list.appendChild(li);
    });
    if (f.warnings.length > 8) {
      var more = document.createElement("li");
      more.textContent = "… and " + (f.warnings.length - 8) + " more";
      list.appendChild(more);
    }
  }

  // ---------------------------------------------------------------- uploads

  author.strokes = {};
  function showStroke() {
    el("stroke-name").textContent = stroke ? stroke.name + " (" + stroke.width + "×" +
      stroke.height + " px)" : "none: the preset's drawn strokes";
    el("stroke-clear").disabled = !stroke;
  }
  function uploadStroke(file) {
    status("reading " + file.name + "…");
    return api("api/upload/stroke?name=" + encodeURIComponent(file.name),
               {method: "POST", body: file}).then(function (s) {
      author.strokes[s.id] = s;
      stroke = s;
      el("width-auto").checked = true;
      showStroke(); buildControls();
      showError("");
      return generate(state(), true);
    }, function (err) { showError(err.message, "stroke_image"); status("stroke image refused"); });
  }
  function uploadMesh(file) {
    status("reading " + file.name + "…");
    return api("api/upload/mesh?name=" + encodeURIComponent(file.name) + "&up=" +
               encodeURIComponent(el("mesh-up").value),
               {method: "POST", body: file}).then(function (m) {
      meshes.push({id: m.id, name: m.name + " (yours, " + m.triangles + " triangles)"});
      fillModels();
      el("author-model").value = m.id;
      showError("");
      return selectMesh(m.id);
    }, function (err) { showError(err.message); status("model refused"); });
  }

  function fillModels() {
    var sel = el("author-model"), v = sel.value;
    sel.textContent = "";
    meshes.forEach(function (m) { sel.add(new Option(m.name, m.id)); });
    if (v) sel.value = v;
  }
  function selectMesh(id) {
    status("loading the model…");
    return api("api/mesh?id=" + encodeURIComponent(id)).then(function (rec) {
      author.meshId = id;
      author.meshRec = rec;
      tamViewer.putMesh(0, rec);
      var hasUV = !!rec.uv;
      el("uv-mesh-label").title = hasUV ? "" : "this mesh has no texture coordinates";
      document.querySelector("input[name=uv][value=mesh]").disabled = !hasUV;
      if (!hasUV && uvMode() === "mesh") setUV("screen");
      status("model " + rec.name + " (" + rec.triangles + " triangles)");
      if (uvMode() === "surface") return loadSurface(id).then(function () { return rec.name; });
      return rec.name;
    }, function (err) { showError(err.message); });
  }

  function uvMode() {
    var r = document.querySelector("input[name=uv]:checked");
    return r ? r.value : "screen";
  }
  function setUV(mode) {
    document.querySelectorAll("input[name=uv]").forEach(function (r) { r.checked = r.value === mode; });
    if (mode !== "surface") {
      tamViewer.set({meshUV: mode === "mesh", surface: false});
      return Promise.resolve(mode);
    }
    return loadSurface(author.meshId);
  }
  author.setUV = setUV;

  // The model's surface coordinates: computed on the server once per model (and
  // cached on disk), drawn by the viewer's own surface mode.
  var surfaces = {};
  function loadSurface(id) {
    var known = surfaces[id];
    if (!known) {
      status("computing the surface coordinates of the model (once per model)…");
      known = surfaces[id] = api("api/surface?id=" + encodeURIComponent(id)).then(
        null, function (err) { delete surfaces[id]; throw err; });
    }
    return known.then(function (s) {
      if (author.meshId !== id || uvMode() !== "surface") return null;
      var rec = {};
      Object.keys(author.meshRec).forEach(function (k) { rec[k] = author.meshRec[k]; });
      rec.surface = s;
      tamViewer.putMesh(0, rec);
      tamViewer.set({meshUV: false, surface: true});
      author.surfaceOf = id;
      status("surface coordinates: " + s.triangles + " triangles");
      return "surface";
    }, function (err) { showError(err.message); return null; });
  }

  // ---------------------------------------------------------------- out

  function saveName() { return el("save-name").value.trim() || "mypack"; }
  function showSaveDir(dir) {
    el("save-dir").textContent = dir ? "saving into " + dir : "no save folder yet";
  }
  function chooseFolder() {
    return post("api/choose-folder", {}).then(function (r) {
      showSaveDir(r.save_dir); return r.save_dir;
    }, function (err) { outMessage(err.message, true); return null; });
  }
  function current() { return author.shown ? author.shown.key : null; }
  author.save = function () {
    outMessage("saving…");
    return post("api/save", {key: current(), name: saveName(), force: el("force").checked})
      .then(function (r) {
        outMessage("wrote " + r.path + (r.ok ? " (inspect: OK)" : " (inspect: FAIL)") + "\n" +
                   r.report, !r.ok);
        return r;
      }, function (err) { outMessage(err.message, true); return null; });
  };
  author.exportAs = function (format) {
    outMessage("exporting " + format + "…");
    return post("api/export", {key: current(), name: saveName() + "-" + format, format: format,
                               force: el("force").checked, mesh: author.meshId})
      .then(function (r) { outMessage(r.message); return r; },
            function (err) { outMessage(err.message, true); return null; });
  };
  function copy(id) {
    var box = el(id);
    box.select();
    if (navigator.clipboard && navigator.clipboard.writeText) {
      navigator.clipboard.writeText(box.value).then(function () {
        outMessage("copied");
      }, function () { outMessage("selected: press Ctrl-C to copy"); });
    } else {
      outMessage("selected: press Ctrl-C to copy");
    }
  }

  // ---------------------------------------------------------------- start

  function startViewer(rec) {
    window.TAMGEN_DATA = {packs: [rec], meshes: [author.firstMesh],
                          border_soft: schema.border_soft,
                          surface_max_anisotropy: schema.surface_max_anisotropy};
    var s = document.createElement("script");
    s.src = "asset?name=viewer.js";
    s.onload = function () {
      var wait = setInterval(function () {
        if (!window.tamViewer || !(tamViewer.ready || tamViewer.error)) return;
        clearInterval(wait);
        tamViewer.onFrame = function () {
          author.drawnKey = author.pendingKey;
          author.lastFrameAt = performance.now();
          if (author.times && author.times.drawn === null) author.times.drawn = author.lastFrameAt;
          var next = author.afterFrame;
          author.afterFrame = null;
          if (next) setTimeout(next, 0);
        };
        author.drawnKey = author.pendingKey;
        author.ready = true;
        var first = author.afterFrame;
        author.afterFrame = null;
        if (first) first();
      }, 20);
    };
    document.body.appendChild(s);
  }

  function wire() {
    schema.presets && Object.keys(schema.presets).forEach(function (p) {
      el("preset").add(new Option(p, p));
    });
    schema.preview_sizes.forEach(function (s) { el("preview").add(new Option(s + " px", String(s))); });
    schema.formats.forEach(function (f) { el("format").add(new Option(f, f)); });
    el("format").add(new Option("every format", "*"));
    meshes = schema.models.map(function (m) { return {id: m.id, name: m.name}; });
    el("preset").addEventListener("change", function () {
      preset = el("preset").value;
      values = presetValues(preset);
      buildControls();
      schedule(0);
    });
    el("seed").addEventListener("change", function () { schedule(0); });
    el("seed-next").addEventListener("click", function () {
      el("seed").value = (parseInt(el("seed").value, 10) || 0) + 1; schedule(0);
    });
    el("preview").addEventListener("change", function () { schedule(0); });
    el("stroke-file").addEventListener("change", function (e) {
      if (e.target.files[0]) uploadStroke(e.target.files[0]);
      e.target.value = "";
    });
    el("stroke-clear").addEventListener("click", function () {
      stroke = null; showStroke(); buildControls(); schedule(0);
    });
    el("width-auto").addEventListener("change", function () { schedule(0); });
    el("mesh-file").addEventListener("change", function (e) {
      if (e.target.files[0]) uploadMesh(e.target.files[0]);
      e.target.value = "";
    });
    el("author-model").addEventListener("change", function () { selectMesh(el("author-model").value); });
    document.querySelectorAll("input[name=uv]").forEach(function (r) {
      r.addEventListener("change", function () { if (r.checked) setUV(r.value); });
    });
    el("undo").addEventListener("click", author.undo);
    el("redo").addEventListener("click", author.redo);
    el("compare").addEventListener("change", function () {
      var v = el("compare").value;
      author.compare(v === "" ? null : parseInt(v, 10));
    });
    el("choose-folder").addEventListener("click", chooseFolder);
    el("save").addEventListener("click", author.save);
    el("export").addEventListener("click", function () {
      var f = el("format").value;
      if (f !== "*") { author.exportAs(f); return; }
      schema.formats.reduce(function (p, fm) {
        return p.then(function () { return author.exportAs(fm); });
      }, Promise.resolve());
    });
    el("save-name").addEventListener("change", function () {
      if (author.shown) showCopies(author.shown);
    });
    el("copy-command").addEventListener("click", function () { copy("command"); });
    el("copy-batch").addEventListener("click", function () { copy("batch"); });
    window.addEventListener("keydown", function (e) {
      if (!(e.ctrlKey || e.metaKey) || e.target.tagName === "INPUT" ||
          e.target.tagName === "TEXTAREA") return;
      if (e.key === "z") { e.preventDefault(); author.undo(); }
      else if (e.key === "y" || e.key === "Z") { e.preventDefault(); author.redo(); }
    });
    showSaveDir(schema.save_dir);
  }

  function boot() {
    api("api/schema").then(function (s) {
      schema = s;
      wire();
      var first = s.start.controls;
      if (first.stroke) author.strokes[first.stroke] = first.stroke_info;
      applyState(first);
      fillModels();
      el("author-model").value = s.start.mesh;
      if (!el("author-model").value) {
        meshes.unshift({id: s.start.mesh, name: s.start.mesh.replace(/^file-/, "") + " (yours)"});
        fillModels();
        el("author-model").value = s.start.mesh;
      }
      author.meshId = s.start.mesh;
      return api("api/mesh?id=" + encodeURIComponent(s.start.mesh));
    }).then(function (rec) {
      author.firstMesh = rec;
      author.meshRec = rec;
      document.querySelector("input[name=uv][value=mesh]").disabled = !rec.uv;
      return generate(state(), true);
    }).catch(function (err) {
      showError("the page could not start: " + err.message);
    });
  }

  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", boot);
  else boot();
})();
