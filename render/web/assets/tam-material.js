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
// fragment (or the threshold map's continuous tone), the pack's levels as the
// textures' own mip chain (never regenerated), screen-space or mesh UVs, the
// light as a uniform.  Tested
// with three.js r160, r170 (shipped in three/) and r187; needs WebGL2.

import { DataTexture, DataUtils, DoubleSide, FrontSide, GLSL3, HalfFloatType, LinearFilter, LinearMipmapLinearFilter,
         NoColorSpace, RawShaderMaterial, RGFormat, RepeatWrapping, Texture, Vector2,
         Vector3 } from "three";

const SHADERS = /*TAMGEN:SHADERS*/null;
const THRESHOLD_RAMP = /*TAMGEN:RAMP*/0.03;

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
    rec = {name: source.name, tones: source.tones, sizes: source.sizes, levels,
           measured: source.measured, thresholds: source.thresholds};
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

// The threshold map (Webb et al. 2002) as tamgen's previewer uploads it, in
// half floats: R the threshold (16 bits in tamgen-data.js), G the ink value,
// the darkness of the pack's darkest tone (read from its own decoded levels),
// the pack's levels as its mipmaps.
function thresholdTexture(rec) {
  const darkest = rec.tones - 1, channel = darkest % 3;
  const mipmaps = rec.thresholds.map((b64, m) => {
    const size = rec.sizes[m], bin = atob(b64), n = bin.length / 2;
    const canvas = new OffscreenCanvas(size, size), ctx = canvas.getContext("2d");
    ctx.drawImage(rec.levels[Math.floor(darkest / 3)][m], 0, 0);  // flipped: rows bottom first
    const ink = ctx.getImageData(0, 0, size, size).data;
    const data = new Uint16Array(2 * n);
    for (let i = 0; i < n; i++) {
      const threshold = (bin.charCodeAt(2 * i) | (bin.charCodeAt(2 * i + 1) << 8)) / 65535;
      data[2 * i] = DataUtils.toHalfFloat(threshold);
      data[2 * i + 1] = DataUtils.toHalfFloat((255 - ink[4 * i + channel]) / 255);
    }
    return {data, width: size, height: size};
  });
  // Rows bottom first, as tamgen uploads them.
  return withMipChain(new DataTexture(mipmaps[0].data, rec.sizes[0], rec.sizes[0], RGFormat,
                                      HalfFloatType), mipmaps);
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
        u_tam_ramp: {value: THRESHOLD_RAMP},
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
