// tam-gltf.js: a three.js GLTFLoader plugin for tamgen's glTF assets (an ES module).
//
//   import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
//   import { TamGLTFPlugin } from "./tam-gltf.js";
//   const loader = new GLTFLoader();
//   loader.register((parser) => new TamGLTFPlugin(parser, {light: [30, 30]}));
//   const gltf = await loader.loadAsync("goblet.glb");  // tamgen export PACK --format gltf
//   scene.add(gltf.scene);
//
// `tamgen export --format gltf` writes the mesh as tamgen's previewer draws it
// and the pack in the vendor extension TAMGEN_hatching (listed in
// extensionsUsed only: any viewer shows the mesh with its plain fallback
// material).  This plugin turns each of the asset's materials into a
// TamMaterial (tam-material.js) reading the asset's surface coordinates: the
// per-vertex layers' tile coordinates and distances, the faces grouped by the
// number of layers that can show on them, the pack's levels as the textures'
// own mip chain (never regenerated) and its threshold map.  Options are
// TamMaterial's (light, tone, contrast, ambient, paper, ink, perPixel) plus
// anisotropy (the textures' anisotropic filtering; tamgen uses 16 on a GPU).

import { DoubleSide, FrontSide } from "three";
import { makeTamPack, TamMaterial } from "./tam-material.js";

export const EXTENSION = "TAMGEN_hatching";

// GLTFLoader's names for glTF attributes (TEXCOORD_n -> uv, uv1, uv2, uv3; others lower case).
function threeAttribute(name) {
  const m = /^TEXCOORD_(\d+)$/.exec(name);
  if (m) return m[1] === "0" ? "uv" : "uv" + m[1];
  if (name === "COLOR_0") return "color";
  return name.toLowerCase();
}

export class TamGLTFPlugin {
  constructor(parser, options = {}) {
    this.parser = parser;
    this.name = EXTENSION;
    this.options = options;
    this.pack = null;
  }

  extension() {
    const ext = this.parser.json.extensions;
    return ext ? ext[EXTENSION] : undefined;
  }

  // The pack: images decoded without flipping (glTF's rows, top first, match the
  // asset's coordinates, v down), the threshold map's stroke numbers and spans alike.
  loadPack() {
    if (this.pack) return this.pack;
    const parser = this.parser, json = parser.json, rec = this.extension().pack;
    const bitmap = (index) => parser.getDependency("bufferView", json.images[index].bufferView)
      .then((buf) => createImageBitmap(new Blob([buf], {type: json.images[index].mimeType}),
                                       {premultiplyAlpha: "none", colorSpaceConversion: "none"}));
    const levels = Promise.all(rec.images.map((row) => Promise.all(row.map(bitmap))));
    // Threshold map: per level and interval, the stroke-number image and span tables.
    const view = (index) => parser.getDependency("bufferView", index)
      .then((buf) => new Uint16Array(buf.slice(0)));
    const thresholds = rec.thresholds ? Promise.all(rec.thresholds.map((level) =>
      Promise.all(level.map((iv) => Promise.all([view(iv.start), view(iv.end)])
        .then(([start, end]) => ({start, end}))))))
      : Promise.resolve(null);
    const index = rec.thresholds ? Promise.all(rec.thresholds.map((level) =>
      Promise.all(level.map((iv) => bitmap(iv.index))))) : Promise.resolve(null);
    this.pack = Promise.all([levels, thresholds, index]).then(([lv, th, ix]) => {
      const pack = makeTamPack({name: rec.name, tones: rec.tones, sizes: rec.sizes,
                                measured: rec.measured, levels: lv, thresholds: th,
                                index: ix});
      const aniso = this.options.anisotropy || 1;
      for (const tex of [...pack.textures, pack.thresholds]) if (tex) tex.anisotropy = aniso;
      return pack;
    });
    return this.pack;
  }

  // Whether any primitive drawn with material `index` has vertex colours.
  usesColors(index) {
    return (this.parser.json.meshes || []).some((mesh) => mesh.primitives.some((p) =>
      p.material === index && p.attributes.COLOR_0 !== undefined));
  }

  loadMaterial(index) {
    const ext = this.extension(), def = this.parser.json.materials[index];
    const own = def.extensions && def.extensions[EXTENSION];
    if (!ext || !own) return null;  // not tamgen's: GLTFLoader's own material
    return this.loadPack().then((pack) => {
      const o = this.options, surface = ext.uv === "surface";
      const options = Object.assign({}, o, {
        uv: surface ? "surface" : "mesh",
        side: def.doubleSided ? DoubleSide : FrontSide,
        vertexColors: o.vertexColors !== undefined ? o.vertexColors : this.usesColors(index),
        uvRepeat: ext.options.uv_repeat
      });
      if (surface) {
        const names = ext.surface.layers.map(threeAttribute);
        Object.assign(options, {
          surfaceLayers: own.surface_layers,
          surfaceAttributes: {uv0: names[0], uv1: names[1], uv2: names[2],
                              distance: threeAttribute(ext.surface.distance)},
          uvScale: 1, hatchAngle: 0,  // the asset's coordinates are in tiles already
          // ... for this frame, when they are tamgen's default (one texel a pixel there):
          // a larger canvas scales them up, as the previewer's larger frame does.
          tilesFrame: o.tilesFrame !== undefined ? o.tilesFrame
            : ext.options.tiles_default ? (ext.options.tiles_frame || [1024, 768]) : null,
          // ... turned onto the first hatching, with v = -t: the strokes' angle mirrors
          strokeAngle: -(ext.options.hatch_angle || 0),
          borderSoft: ext.surface.border_soft
        });
      }
      const material = new TamMaterial(pack, options);
      material.name = def.name || "";
      return material;
    });
  }
}
