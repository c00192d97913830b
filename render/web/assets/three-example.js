// The three.js example of a tamgen web export: tam-material.js on two meshes.
import * as THREE from "three";
import { loadTamPack, TamMaterial } from "./tam-material.js";

const data = window.TAMGEN_DATA;
const params = new URLSearchParams(location.search);
const state = window.tamExample = {ready: false, error: null, frames: 0};

function typed(b64, kind) {
  const bin = atob(b64), bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return kind === "f32" ? new Float32Array(bytes.buffer)
    : kind === "u16" ? new Uint16Array(bytes.buffer) : new Uint32Array(bytes.buffer);
}

// The export's mesh (tamgen-data.js) as a BufferGeometry.
function exportedGeometry(rec) {
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.BufferAttribute(typed(rec.position, "f32"), 3));
  g.setAttribute("normal", new THREE.BufferAttribute(typed(rec.normal, "f32"), 3));
  if (rec.uv) g.setAttribute("uv", new THREE.BufferAttribute(typed(rec.uv, "f32"), 2));
  g.setIndex(new THREE.BufferAttribute(typed(rec.index, rec.index_type), 1));
  return g;
}

async function main() {
  const renderer = new THREE.WebGLRenderer({antialias: true});
  renderer.setPixelRatio(window.devicePixelRatio);
  renderer.setSize(window.innerWidth, window.innerHeight);
  renderer.setClearColor(0xffffff);
  document.body.prepend(renderer.domElement);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(30, window.innerWidth / window.innerHeight, 0.1, 50);
  camera.position.set(0, 0, 6.5);

  const pack = await loadTamPack(data.packs[0]);
  const light = (params.get("light") || "30,30").split(",").map(Number);
  const tone = params.get("tone") || undefined;  // threshold (when the pack has one) or blend
  const screen = new TamMaterial(pack, {uv: "screen", light, tone, referenceDistance: 6.5});
  const meshUV = new TamMaterial(pack, {uv: "mesh", light, tone, uvRepeat: 1.5});

  const left = new THREE.Mesh(exportedGeometry(data.meshes[0]), screen);
  left.position.x = -1.15;
  const knot = new THREE.TorusKnotGeometry(0.6, 0.2, 256, 24);
  // Its u runs once along a tube about nine times longer than it is round:
  // stretch u so that the hatching keeps its aspect.
  const uvs = knot.attributes.uv.array;
  for (let i = 0; i < uvs.length; i += 2) uvs[i] *= 9;
  const right = new THREE.Mesh(knot, meshUV);
  right.position.x = 1.15;
  scene.add(left, right);
  const turn = (yaw, pitch) => {
    for (const m of [left, right]) m.rotation.set(pitch * Math.PI / 180, yaw * Math.PI / 180, 0);
  };
  let yaw = 20, pitch = 15, lightAz = light[0], lightEl = light[1];
  turn(yaw, pitch);

  const render = () => { renderer.render(scene, camera); state.frames++; };
  let drag = null;
  const canvas = renderer.domElement;
  canvas.addEventListener("contextmenu", (e) => e.preventDefault());
  canvas.addEventListener("pointerdown", (e) => {
    canvas.setPointerCapture(e.pointerId);
    drag = {x: e.clientX, y: e.clientY, light: e.button === 2 || e.shiftKey};
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.light) {
      lightAz += dx * 0.5;
      lightEl = Math.max(-90, Math.min(90, lightEl - dy * 0.5));
      for (const m of [screen, meshUV]) m.setLight([lightAz, lightEl]);
    } else {
      yaw += dx * 0.5;
      pitch = Math.max(-90, Math.min(90, pitch + dy * 0.5));
      turn(yaw, pitch);
    }
    render();
  });
  canvas.addEventListener("pointerup", () => { drag = null; });
  window.addEventListener("resize", () => {
    camera.aspect = window.innerWidth / window.innerHeight;
    camera.updateProjectionMatrix();
    renderer.setSize(window.innerWidth, window.innerHeight);
    render();
  });
  render();
  Object.assign(state, {ready: true, renderer, scene, camera, three: THREE.REVISION,
                        setLight: (az, el) => {
                          lightAz = az; lightEl = el;
                          for (const m of [screen, meshUV]) m.setLight([az, el]);
                          render();
                        }});
}

main().catch((err) => {
  state.error = String(err && err.message || err);
  console.error(err);
});
