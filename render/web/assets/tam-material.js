// tam-material.js: a tamgen tonal art map as a three.js material (an ES module).
//
//   import * as THREE from "three";
//   import { loadTamPack, TamMaterial } from "./tam-material.js";
//   const pack = await loadTamPack(TAMGEN_DATA.packs[0]);  // or a packed-rgb export's URL
//   const material = new TamMaterial(pack, { uv: "screen", light: [30, 30] });
//   scene.add(new THREE.Mesh(geometry, material));
//
// It is tamgen's own sketch shader (shaders/sketch.vert + .frag with
// tam_sampling.glsl and lighting.glsl), translated to GLSL ES 3.00 when this
// file was exported, as a RawShaderMaterial (a ShaderMaterial that adds no
// code of its own): per-vertex tone -> floor/ceiling weights blended per
// fragment (or the threshold map: the pack's own tones, its strokes turning on
// one by one between them), the pack's levels as the
// textures' own mip chain (never regenerated), screen-space or mesh UVs, the
// light as a uniform; screen-space, mesh or lapped surface UVs (the
// attributes of a `tamgen export --format gltf` asset, see tam-gltf.js);
// TamToonMaterial is the previewer's toon shader.  Uniform names are the
// previewer's (u_light, u_tam_tones, u_uv_scale, ...).  Tested with three.js
// r160, r170 (shipped in three/) and r187; needs WebGL2.

import { ClampToEdgeWrapping, DataArrayTexture, DataTexture, DataUtils, DoubleSide, FrontSide,
         GLSL3, HalfFloatType, LinearFilter, LinearMipmapLinearFilter, LinearMipmapNearestFilter,
         NearestFilter, NoColorSpace, RawShaderMaterial, RGBAFormat, RepeatWrapping, Texture,
         UnsignedByteType, Vector2, Vector3 } from "three";

const SHADERS = /*TAMGEN:SHADERS*/null;
// render/surface/layers.py BORDER_SOFT: widest handover between two patch layers.
const BORDER_SOFT = /*TAMGEN:BORDER_SOFT*/0.006;
// render/surface/draw.py MAX_ANISOTROPY: how much longer along the strokes than
// across them a pixel's footprint may be at one level (surface UVs, no anisotropic filter).
const MAX_ANISOTROPY = /*TAMGEN:MAX_ANISOTROPY*/4;
// Whether this browser's WebGL2 rasterises on the CPU (SwiftShader, llvmpipe): the
// previewer's rule for its surface quality setting in a window that turns the model
// (render/surface/draw.py resolve_quality, interactive).
let software = null;
export function softwareRenderer() {
  if (software === null) {
    const gl = new OffscreenCanvas(1, 1).getContext("webgl2");
    const info = gl && gl.getExtension("WEBGL_debug_renderer_info");
    const name = gl ? String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER)) : "";
    software = /swiftshader|llvmpipe|softpipe|swrast|lavapipe/i.test(name);
  }
  return software;
}

// three.js's names for what tamgen's shaders call their inputs.
const THREE_NAMES = {
  in_position: "position", in_normal: "normal", in_uv: "uv", in_color: "color",
  u_mv: "modelViewMatrix", u_proj: "projectionMatrix", u_normal_matrix: "normalMatrix"
};

/** Unit vector towards the light in view space: azimuth 0 = from the viewer,
 *  +90 = from the right; elevation up from the horizontal (degrees), as tamgen's. */
export function lightDirection(azimuth, elevation) {
  const az = azimuth * Math.PI / 180, el = elevation * Math.PI / 180;
  return new Vector3(Math.cos(el) * Math.sin(az), Math.sin(el), Math.cos(el) * Math.cos(az));
}

function bitmap(blob) {
  // flipY: texture row 0 is the image's last row, as tamgen's previewer uploads it.
  return createImageBitmap(blob, {premultiplyAlpha: "none", colorSpaceConversion: "none",
                                  imageOrientation: "flipY"});
}

function base64Blob(b64) {
  const bin = atob(b64), out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return new Blob([out], {type: "image/png"});
}

/**
 * Load a pack: an entry of `TAMGEN_DATA.packs` (tamgen-data.js of a web
 * export) or the URL of a `tamgen export --format packed-rgb` folder.
 * Resolves to {name, tones, sizes, textures}: one three.js Texture per RGB
 * image (tones 3k..3k+2 in R, G, B), its mipmaps the pack's own levels.
 */
export async function loadTamPack(source) {
  let rec;
  if (typeof source === "string") {
    const base = source.endsWith("/") ? source : source + "/";
    const manifest = await (await fetch(base + "manifest.json")).json();
    if (manifest.export !== "packed-rgb")
      throw new Error(`${base} is a ${manifest.export} export; use --format packed-rgb`);
    const levels = await Promise.all(manifest.images.map((img) =>
      Promise.all(img.files.map(async (f) => bitmap(await (await fetch(base + f)).blob())))));
    rec = {name: manifest.name, tones: manifest.tones, sizes: manifest.sizes, levels,
           measured: manifest.measured.map((row) => row[0]), thresholds: null};
  } else {
    const levels = await Promise.all(source.images.map((imgs) =>
      Promise.all(imgs.map((b64) => bitmap(base64Blob(b64))))));
    const index = source.thresholds ? await Promise.all(source.thresholds.map((level) =>
      Promise.all(level.map((interval) => bitmap(base64Blob(interval.index)))))) : null;
    rec = {name: source.name, tones: source.tones, sizes: source.sizes, levels,
           measured: source.measured, thresholds: source.thresholds, index};
  }
  return makeTamPack(rec);  // flipped by createImageBitmap: rows bottom first
}

function pixels(image, size) {  // RGBA bytes of a decoded (flipped) image: rows bottom first
  const canvas = new OffscreenCanvas(size, size), ctx = canvas.getContext("2d");
  ctx.drawImage(image, 0, 0);
  return ctx.getImageData(0, 0, size, size).data;
}

// The threshold map as tamgen's previewer uploads it (tamgen.threshold.tone_layers),
// in half floats: a 2D array texture, layer k = the interval from tone k-1 (paper for
// k = 0) to tone k, RGBA = (lighter tone, darker tone, start and end of the texel's
// stroke span), the pack's levels as its mip chain.  The tones come from the pack's
// own decoded levels, the spans from each texel's stroke number (a PNG) and the
// strokes' span tables in tamgen-data.js.  three.js uploads only level 0 of an array
// texture; TamMaterial uploads the others on first use (userData.tamLevels).
function thresholdTexture(rec) {
  const n = rec.tones;
  const mipmaps = rec.sizes.map((size, m) => {
    const texels = size * size, data = new Uint16Array(4 * n * texels);
    const tones = rec.levels.map((lv) => pixels(lv[m], size));
    for (let k = 0; k < n; k++) {
      const ids = pixels(rec.index[m][k], size);
      const start = thresholdValues(rec.thresholds[m][k].start);
      const end = thresholdValues(rec.thresholds[m][k].end);
      const dark = tones[Math.floor(k / 3)], dc = k % 3;
      const light = k ? tones[Math.floor((k - 1) / 3)] : null, lc = (k - 1) % 3;
      for (let i = 0; i < texels; i++) {
        const j = ids[4 * i] * 256 + ids[4 * i + 1], o = 4 * (k * texels + i);
        data[o] = DataUtils.toHalfFloat(light ? light[4 * i + lc] / 255 : 1);
        data[o + 1] = DataUtils.toHalfFloat(dark[4 * i + dc] / 255);
        data[o + 2] = DataUtils.toHalfFloat(start[j] / 65535);
        data[o + 3] = DataUtils.toHalfFloat(end[j] / 65535);
      }
    }
    return {data, width: size, height: size, depth: n};
  });
  const tex = new DataArrayTexture(mipmaps[0].data, rec.sizes[0], rec.sizes[0], n);
  tex.format = RGBAFormat;
  tex.type = HalfFloatType;
  tex.userData.tamLevels = mipmaps;
  return withMipChain(tex, mipmaps);  // rows bottom first, as tamgen uploads them
}

// The coarser levels of a threshold map (see thresholdTexture), once.
function uploadLevels(renderer, tex) {
  const levels = tex.userData.tamLevels;
  if (!levels) return;
  renderer.initTexture(tex);
  const gl = renderer.getContext(), glTexture = renderer.properties.get(tex).__webglTexture;
  renderer.state.bindTexture(gl.TEXTURE_2D_ARRAY, glTexture);
  gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
  gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
  gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
  for (let m = 1; m < levels.length; m++) {
    const lv = levels[m];
    gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, m, 0, 0, 0, lv.width, lv.height, lv.depth, gl.RGBA,
                     gl.HALF_FLOAT, lv.data);
  }
  delete tex.userData.tamLevels;
}

// 16-bit span tables: base64 little-endian (tamgen-data.js) or a Uint16Array (a glTF view).
function thresholdValues(source) {
  if (typeof source !== "string") return source;
  const bin = atob(source), out = new Uint16Array(bin.length / 2);
  for (let i = 0; i < out.length; i++) out[i] = bin.charCodeAt(2 * i) | (bin.charCodeAt(2 * i + 1) << 8);
  return out;
}

/**
 * A pack from decoded parts (what loadTamPack and tam-gltf.js build):
 * {name, tones, sizes, measured, levels: levels[k][m] ImageBitmaps of the RGB images,
 *  thresholds: per level and interval {start, end} span tables (Uint16Array or base64)
 *  with index: index[m][k] ImageBitmaps of each texel's stroke number, or null}.  The bitmaps' row order
 * is the texture's: rows bottom first for tamgen's GL coordinates, top first for glTF's.
 */
export function makeTamPack(rec) {
  const textures = rec.levels.map((levels) => {
    const tex = withMipChain(new Texture(levels[0]), levels);
    tex.flipY = false;                 // the bitmaps are in texture row order already
    tex.premultiplyAlpha = false;
    return tex;
  });
  return {name: rec.name, tones: rec.tones, sizes: rec.sizes, textures,
          measured: rec.measured, thresholds: rec.thresholds ? thresholdTexture(rec) : null};
}

// A texture whose mipmaps are the pack's own levels, uploaded one by one and never
// regenerated (each coarser level has fewer strokes, not blurrier ones); linear
// data, not sRGB colour; trilinear, tiled.
function withMipChain(tex, mipmaps) {
  tex.mipmaps = mipmaps;
  tex.generateMipmaps = false;
  tex.colorSpace = NoColorSpace;
  tex.minFilter = LinearMipmapLinearFilter;
  tex.magFilter = LinearFilter;
  tex.wrapS = tex.wrapT = RepeatWrapping;
  tex.needsUpdate = true;
  return tex;
}

// tamgen/tone_map.py: the measured tones, made non-decreasing.
function toneMap(measured) {
  let top = 0;
  return measured.map((v) => (top = Math.max(top, Math.min(1, Math.max(0, v)))));
}

/**
 * A pack as a material.  Options:
 *   uv: "screen" (planar in screen space, tamgen's default), "mesh" (the geometry's uv)
 *     or "surface" (lapped patch layers: a tamgen glTF asset's coordinates)
 *   tone: "threshold" (one fetch of the threshold map, continuous tone; the default when
 *     the pack has one) or "blend" (Praun's blend of the two nearest tones)
 *   contrast: exponent on the light before it becomes darkness (1)
 *   light: [azimuth, elevation] in degrees (view space), or a view-space Vector3
 *   perPixel: light per pixel instead of per vertex
 *   ambient (0.1), paper ("#fff" as [r, g, b] 0..1), ink ([0, 0, 0])
 *   vertexColors: the geometry's color attribute darkens the tone (tamgen's texture tone)
 *   strokeScale: screen pixels per texel of the finest level (screen UVs; 1)
 *   referenceDistance: camera distance where strokeScale holds; farther objects get
 *     denser coordinates and the pack's coarser levels, as tamgen's previewer does
 *   uvRepeat: tile repeats per unit of mesh UV (4)
 *   side: FrontSide (default) or DoubleSide (back faces drawn and lit on their own side)
 * Surface UVs (uv: "surface"):
 *   surfaceLayers: patch layers the faces of this geometry can show (1, 2 or 3)
 *   surfaceAttributes: the geometry's attribute names of the layers' coordinates and
 *     distances: {uv0, uv1, uv2, distance} (tam-gltf.js fills them in)
 *   uvScale: tiles per coordinate unit (1: a glTF asset's coordinates are in tiles);
 *     tilesFrame: [width, height], the frame those tiles were made for (a glTF asset's
 *     default tiles: tamgen's 1024x768), scaled by the drawing buffer's height over
 *     that height, as tamgen's previewer gives a larger frame more tiles (one texel
 *     about one pixel: the strokes keep the pack's pixel width on any canvas); null
 *     (the default) keeps uvScale as given;
 *     hatchAngle: degrees the coordinates are turned by (0); borderSoft: widest handover
 *     between two layers, in distance units (tamgen's 0.006); strokeAngle: the pack's
 *     first hatch angle in the coordinates' tile axes, across which the level of detail
 *     is chosen (hatchAngle by default; a glTF asset's coordinates are turned already)
 *   surfaceQuality: "auto" (quality on a GPU, speed where WebGL rasterises on the CPU),
 *     "speed" or "quality", as tamgen render --surface-quality
 */
export class TamMaterial extends RawShaderMaterial {
  constructor(pack, options = {}) {
    const uv = options.uv || "screen";
    if (uv !== "screen" && uv !== "mesh" && uv !== "surface")
      throw new Error(`uv must be "screen", "mesh" or "surface"`);
    const tone = options.tone || (pack.thresholds ? "threshold" : "blend");
    if (tone !== "threshold" && tone !== "blend") throw new Error(`tone must be "threshold" or "blend"`);
    if (tone === "threshold" && !pack.thresholds)
      throw new Error(`pack ${pack.name} has no threshold map; use tone: "blend"`);
    const defines = Object.assign({}, THREE_NAMES, {
      TAM_TONES: pack.tones, PER_PIXEL: options.perPixel ? 1 : 0, MESH_UV: uv === "mesh" ? 1 : 0,
      TONE_THRESHOLD: tone === "threshold" ? 1 : 0, MODULATE: options.vertexColors ? 1 : 0,
      SURFACE_UV: uv === "surface" ? 1 : 0,
      // Back faces get their own tone only when they are drawn (side: DoubleSide).
      TWO_SIDED: options.side === DoubleSide ? 1 : 0
    }, uv === "surface" ? surfaceDefines(options) : {});
    super({
      glslVersion: GLSL3,
      side: options.side !== undefined ? options.side : FrontSide,
      vertexShader: SHADERS["sketch.vert"],
      fragmentShader: SHADERS["sketch.frag"],
      defines,
      uniforms: {
        u_tam: {value: pack.textures},
        u_thresholds: {value: pack.thresholds},
        u_tam_max_level: {value: pack.sizes.length - 1},
        u_tam_tones: {value: toneMap(pack.measured)},
        u_tam_contrast: {value: options.contrast || 1},
        u_light: {value: new Vector3(0, 0, 1)},
        u_ambient: {value: options.ambient !== undefined ? options.ambient : 0.1},
        u_paper: {value: new Vector3(...(options.paper || [1, 1, 1]))},
        u_ink: {value: new Vector3(...(options.ink || [0, 0, 0]))},
        u_tile_px: {value: pack.sizes[0]},
        u_uv_origin: {value: new Vector2(0, 0)},
        u_uv_repeat: {value: options.uvRepeat !== undefined ? options.uvRepeat : 4},
        u_uv_scale: {value: options.uvScale !== undefined ? options.uvScale : 1},
        u_hatch_axis: {value: hatchAxis(options.hatchAngle || 0)},
        u_border_soft: {value: options.borderSoft !== undefined ? options.borderSoft : BORDER_SOFT},
        // Surface UVs: the footprint across the strokes sets the level (surface_sampling.glsl).
        u_stroke_across: {value: strokeAcross(options.strokeAngle !== undefined
                                                ? options.strokeAngle : options.hatchAngle || 0)},
        u_max_anisotropy: {value: MAX_ANISOTROPY},
        // The sampled textures' anisotropic filtering, as three.js applies it (onBeforeRender).
        u_anisotropy: {value: 1}
      }
    });
    if (uv === "surface" && tone === "threshold") {
      // The previewer's surface quality: trilinear (anisotropic on a GPU) or the nearest
      // level, set on the pack's threshold map before its first upload (a pack drawn
      // both with surface and other coordinates takes the surface setting).
      const quality = this.defines.SURFACE_QUALITY === 1;
      pack.thresholds.minFilter = quality ? LinearMipmapLinearFilter : LinearMipmapNearestFilter;
      if (this.defines.SURFACE_ANISOTROPIC) pack.thresholds.anisotropy = 16;
    }
    this.pack = pack;
    this.options = Object.assign({}, options);
    this.uvMode = uv;
    this.tone = tone;
    this.strokeScale = options.strokeScale || 1;
    this.referenceDistance = options.referenceDistance || null;
    this.tilesFrame = uv === "surface" && options.tilesFrame ? options.tilesFrame : null;
    this.setLight(options.light || [30, 30]);
  }

  /** The light: [azimuth, elevation] in degrees, or a view-space direction. */
  setLight(light) {
    const v = Array.isArray(light) ? lightDirection(light[0], light[1]) : light.clone();
    this.uniforms.u_light.value.copy(v.normalize());
  }

  // GLTFLoader clones every material it assigns; a clone is the same pack and options.
  clone() {
    const copy = new this.constructor(this.pack, this.options);
    copy.name = this.name;
    copy.uniforms.u_light.value.copy(this.uniforms.u_light.value);
    copy.strokeScale = this.strokeScale;
    copy.referenceDistance = this.referenceDistance;
    return copy;
  }

  // Screen UVs are centred on the object's screen position and scaled with
  // the pixel ratio (and, with referenceDistance, with the object's distance).
  onBeforeRender(renderer, scene, camera, geometry, object) {
    if (this.tone === "threshold") uploadLevels(renderer, this.pack.thresholds);
    if (this.defines.SURFACE_ANISOTROPIC) {
      // The anisotropic programs choose their level for the textures' own filter
      // (surface_sampling.glsl surfaceSharpTaps); three.js clamps to the device's most.
      const tex = this.tone === "threshold" ? this.pack.thresholds : this.pack.textures[0];
      this.uniforms.u_anisotropy.value = Math.max(1, Math.min(
        tex.anisotropy || 1, renderer.capabilities.getMaxAnisotropy()));
    }
    if (this.tilesFrame) {
      // mapping.default_tiles: the tiles grow with the frame's height (its zoom, which a
      // person turns, leaves them be, so the strokes stay on the surface).
      const height = renderer.getDrawingBufferSize(new Vector2()).y;
      const given = this.options.uvScale !== undefined ? this.options.uvScale : 1;
      this.uniforms.u_uv_scale.value = given * height / this.tilesFrame[1];
    }
    if (this.uvMode !== "screen") return;
    const size = renderer.getDrawingBufferSize(new Vector2());
    const centre = new Vector3().setFromMatrixPosition(object.matrixWorld);
    const distance = centre.distanceTo(new Vector3().setFromMatrixPosition(camera.matrixWorld));
    centre.project(camera);
    this.uniforms.u_uv_origin.value.set((centre.x * 0.5 + 0.5) * size.x,
                                        (centre.y * 0.5 + 0.5) * size.y);
    let scale = this.strokeScale * renderer.getPixelRatio();
    if (this.referenceDistance && distance > 0)
      scale *= Math.min(1, this.referenceDistance / distance);
    this.uniforms.u_tile_px.value = this.pack.sizes[0] * scale;
  }
}

// (cos, sin) of the angle the surface coordinates are turned by (shaders/surface_uv.glsl).
function hatchAxis(degrees) {
  const a = degrees * Math.PI / 180;
  return new Vector2(Math.cos(a), Math.sin(a));
}

// (sin, cos): across the first hatch angle in GL's tile axes (surface_sampling.glsl).
function strokeAcross(degrees) {
  const a = degrees * Math.PI / 180;
  return new Vector2(Math.sin(a), Math.cos(a));
}

// The sketch shader's surface inputs (in_uv0.., in_distance) under the geometry's names,
// and the previewer's surface quality setting (options.surfaceQuality: "auto" = quality on
// a GPU, speed where WebGL rasterises on the CPU, as the previewer's window chooses;
// render/surface/draw.py).  Quality reconstructs the pack's texels with a cubic
// (shaders/surface_sampling.glsl SURFACE_SHARP): five fetches where speed takes one.
function surfaceDefines(options) {
  const layers = options.surfaceLayers || 3;
  if (!(layers >= 1 && layers <= 3)) throw new Error("surfaceLayers must be 1, 2 or 3");
  const asked = options.surfaceQuality || "auto";
  if (!["auto", "speed", "quality"].includes(asked))
    throw new Error(`surfaceQuality must be "auto", "speed" or "quality"`);
  const quality = asked === "auto" ? !softwareRenderer() : asked === "quality";
  const names = Object.assign({uv0: "tamUV0", uv1: "tamUV1", uv2: "tamUV2",
                               distance: "tamDistance"}, options.surfaceAttributes || {});
  return {SURFACE_LAYERS: layers, in_uv0: names.uv0, in_uv1: names.uv1, in_uv2: names.uv2,
          in_distance: names.distance, SURFACE_QUALITY: quality ? 1 : 0,
          // llvmpipe's and SwiftShader's anisotropic samplers cost minutes per frame.
          SURFACE_ANISOTROPIC: quality && !softwareRenderer() ? 1 : 0};
}

/**
 * tamgen's toon shading (shaders/toon.*): the light intensity indexes a
 * two-colour ramp, NEAREST-sampled, so the shadow edge is hard.  Options:
 *   color: the lit colour [r, g, b] 0..1 (tamgen's #e0a040), shadow: the shadow
 *   band's brightness relative to it (0.55), threshold: intensity where lit turns
 *   to shadow (0.5), light, ambient (0.1), perPixel, side, vertexColors (tint by the
 *   geometry's color attribute: lit white, shadow grey, as tamgen does)
 */
export class TamToonMaterial extends RawShaderMaterial {
  constructor(options = {}) {
    const shadow = options.shadow !== undefined ? options.shadow : 0.55;
    const lit = options.vertexColors ? [1, 1, 1] : (options.color || [224 / 255, 160 / 255, 64 / 255]);
    // As tamgen rounds the ramp's texels (numpy's half-to-even on 0..255).
    const byte = (v) => roundHalfEven(v);
    const litBytes = lit.map((c) => Math.round(c * 255));
    const shadowBytes = options.vertexColors ? [1, 1, 1].map(() => byte(255 * shadow))
      : litBytes.map((c) => byte(c * shadow));
    const ramp = new DataTexture(new Uint8Array([...shadowBytes, 255, ...litBytes, 255]), 2, 1,
                                 RGBAFormat, UnsignedByteType);
    ramp.magFilter = ramp.minFilter = NearestFilter;
    ramp.wrapS = ramp.wrapT = ClampToEdgeWrapping;
    ramp.colorSpace = NoColorSpace;
    ramp.generateMipmaps = false;
    ramp.needsUpdate = true;
    super({
      glslVersion: GLSL3,
      side: options.side !== undefined ? options.side : FrontSide,
      vertexShader: SHADERS["toon.vert"],
      fragmentShader: SHADERS["toon.frag"],
      defines: Object.assign({}, THREE_NAMES, {PER_PIXEL: options.perPixel ? 1 : 0}),
      uniforms: {
        u_ramp: {value: ramp},
        u_bands: {value: 2},
        u_threshold: {value: options.threshold !== undefined ? options.threshold : 0.5},
        u_use_vertex_color: {value: options.vertexColors ? 1 : 0},
        u_light: {value: new Vector3(0, 0, 1)},
        u_ambient: {value: options.ambient !== undefined ? options.ambient : 0.1}
      }
    });
    this.options = Object.assign({}, options);
    this.setLight(options.light || [30, 30]);
  }

  setLight(light) {
    const v = Array.isArray(light) ? lightDirection(light[0], light[1]) : light.clone();
    this.uniforms.u_light.value.copy(v.normalize());
  }

  clone() {
    const copy = new this.constructor(this.options);
    copy.name = this.name;
    copy.uniforms.u_light.value.copy(this.uniforms.u_light.value);
    return copy;
  }
}

function roundHalfEven(x) {  // numpy's rounding, so ramp colours match the previewer's
  const r = Math.round(x);
  return (Math.abs(x % 1) === 0.5 && r % 2 !== 0) ? r - 1 : r;
}
