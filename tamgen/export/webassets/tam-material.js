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
// light as a uniform.  Tested
// with three.js r160, r170 (shipped in three/) and r187; needs WebGL2.

import { DataArrayTexture, DataUtils, DoubleSide, FrontSide, GLSL3, HalfFloatType, LinearFilter,
         LinearMipmapLinearFilter, NoColorSpace, RawShaderMaterial, RGBAFormat, RepeatWrapping,
         Texture, Vector2, Vector3 } from "three";

const SHADERS = /*TAMGEN:SHADERS*/null;

// three.js's names for what tamgen's shaders call their inputs.
const THREE_NAMES = {
  in_position: "position", in_normal: "normal", in_uv: "uv",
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
  const textures = rec.levels.map((levels) => {
    const tex = withMipChain(new Texture(levels[0]), levels);
    tex.flipY = false;                 // done by createImageBitmap
    tex.premultiplyAlpha = false;
    return tex;
  });
  return {name: rec.name, tones: rec.tones, sizes: rec.sizes, textures,
          measured: rec.measured, thresholds: rec.thresholds ? thresholdTexture(rec) : null};
}

function pixels(image, size) {  // RGBA bytes of a decoded (flipped) image: rows bottom first
  const canvas = new OffscreenCanvas(size, size), ctx = canvas.getContext("2d");
  ctx.drawImage(image, 0, 0);
  return ctx.getImageData(0, 0, size, size).data;
}

function u16(b64) {
  const bin = atob(b64), out = new Uint16Array(bin.length / 2);
  for (let i = 0; i < out.length; i++) out[i] = bin.charCodeAt(2 * i) | (bin.charCodeAt(2 * i + 1) << 8);
  return out;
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
      const start = u16(rec.thresholds[m][k].start), end = u16(rec.thresholds[m][k].end);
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

// render/tone_map.py: the measured tones, made non-decreasing.
function toneMap(measured) {
  let top = 0;
  return measured.map((v) => (top = Math.max(top, Math.min(1, Math.max(0, v)))));
}

/**
 * A pack as a material.  Options:
 *   uv: "screen" (planar in screen space, tamgen's default) or "mesh" (the geometry's uv)
 *   tone: "threshold" (one fetch of the threshold map, continuous tone; the default when
 *     the pack has one) or "blend" (Praun's blend of the two nearest tones)
 *   contrast: exponent on the light before it becomes darkness (1)
 *   light: [azimuth, elevation] in degrees (view space), or a view-space Vector3
 *   perPixel: light per pixel instead of per vertex
 *   ambient (0.1), paper ("#fff" as [r, g, b] 0..1), ink ([0, 0, 0])
 *   strokeScale: screen pixels per texel of the finest level (screen UVs; 1)
 *   referenceDistance: camera distance where strokeScale holds; farther objects get
 *     denser coordinates and the pack's coarser levels, as tamgen's previewer does
 *   uvRepeat: tile repeats per unit of mesh UV (4)
 *   side: FrontSide (default) or DoubleSide (back faces drawn and lit on their own side)
 */
export class TamMaterial extends RawShaderMaterial {
  constructor(pack, options = {}) {
    const uv = options.uv || "screen";
    if (uv !== "screen" && uv !== "mesh") throw new Error(`uv must be "screen" or "mesh"`);
    const tone = options.tone || (pack.thresholds ? "threshold" : "blend");
    if (tone !== "threshold" && tone !== "blend") throw new Error(`tone must be "threshold" or "blend"`);
    if (tone === "threshold" && !pack.thresholds)
      throw new Error(`pack ${pack.name} has no threshold map; use tone: "blend"`);
    const defines = Object.assign({}, THREE_NAMES, {
      TAM_TONES: pack.tones, PER_PIXEL: options.perPixel ? 1 : 0, MESH_UV: uv === "mesh" ? 1 : 0,
      TONE_THRESHOLD: tone === "threshold" ? 1 : 0, MODULATE: 0, SURFACE_UV: 0,
      // Back faces get their own tone only when they are drawn (side: DoubleSide).
      TWO_SIDED: options.side === DoubleSide ? 1 : 0
    });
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
        u_uv_repeat: {value: options.uvRepeat !== undefined ? options.uvRepeat : 4}
      }
    });
    this.pack = pack;
    this.uvMode = uv;
    this.tone = tone;
    this.strokeScale = options.strokeScale || 1;
    this.referenceDistance = options.referenceDistance || null;
    this.setLight(options.light || [30, 30]);
  }

  /** The light: [azimuth, elevation] in degrees, or a view-space direction. */
  setLight(light) {
    const v = Array.isArray(light) ? lightDirection(light[0], light[1]) : light.clone();
    this.uniforms.u_light.value.copy(v.normalize());
  }

  // Screen UVs are centred on the object's screen position and scaled with
  // the pixel ratio (and, with referenceDistance, with the object's distance).
  onBeforeRender(renderer, scene, camera, geometry, object) {
    if (this.tone === "threshold") uploadLevels(renderer, this.pack.thresholds);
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
