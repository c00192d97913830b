// The glTF example of a tamgen web export: a .glb through GLTFLoader + tam-gltf.js,
// framed as tamgen's previewer frames a model (render/camera.py).
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
import { TamGLTFPlugin } from "./tam-gltf.js";

const params = new URLSearchParams(location.search);
const state = window.tamGltf = window.tamGltf || {ready: false, error: null, frames: 0};
const FOV_Y_DEG = 30, MARGIN = 1.08, RAD = Math.PI / 180;

// render/camera.py: the distance at which the unit sphere fits the frame at zoom 1.
function cameraDistance(w, h, zoom) {
  const halfY = FOV_Y_DEG * RAD / 2, halfX = Math.atan(Math.tan(halfY) * w / h);
  return MARGIN / Math.sin(Math.min(halfX, halfY)) / zoom;
}

function pair(key, fallback) {
  const v = (params.get(key) || "").split(",").map(Number);
  return v.length === 2 && v.every(Number.isFinite) ? v : fallback;
}

async function main() {
  if (state.error) return;
  const renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
  renderer.setPixelRatio(window.devicePixelRatio);
  renderer.setSize(window.innerWidth, window.innerHeight);
  renderer.setClearColor(0xffffff);
  document.body.prepend(renderer.domElement);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(FOV_Y_DEG, window.innerWidth / window.innerHeight,
                                             0.05, 50);
  let zoom = Number(params.get("zoom")) > 0 ? Number(params.get("zoom")) : 1;
  const place = () => {
    camera.aspect = window.innerWidth / window.innerHeight;
    const d = cameraDistance(window.innerWidth, window.innerHeight, zoom);
    camera.position.set(0, 0, d);
    camera.near = Math.max(d - 1.5, 0.02);
    camera.far = d + 1.5;
    camera.updateProjectionMatrix();
  };
  place();

  let light = pair("light", [30, 30]), [yaw, pitch] = pair("rotate", [0, 15]);
  const tone = params.get("tone") || undefined;  // threshold (when the pack has one) or blend
  // Surface coordinates: auto, speed or quality (tam-material.js surfaceQuality).
  const surfaceQuality = params.get("quality") || undefined;
  const loader = new GLTFLoader();
  loader.register((parser) => new TamGLTFPlugin(parser, {light, tone, surfaceQuality}));
  const gltf = await loader.loadAsync(params.get("glb") || "model.glb");
  const model = gltf.scene;
  scene.add(model);
  const materials = [];
  model.traverse((o) => { if (o.isMesh && o.material.setLight) materials.push(o.material); });
  // Pitch about +x after yaw about +y, as tamgen turns a model.
  const turn = () => model.rotation.set(pitch * RAD, yaw * RAD, 0, "XYZ");
  const setLight = (az, el) => { light = [az, el]; for (const m of materials) m.setLight(light); };
  turn();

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
    if (drag.light) setLight(light[0] + dx * 0.5, Math.max(-90, Math.min(90, light[1] - dy * 0.5)));
    else { yaw += dx * 0.5; pitch = Math.max(-90, Math.min(90, pitch + dy * 0.5)); turn(); }
    render();
  });
  canvas.addEventListener("pointerup", () => { drag = null; });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    zoom = Math.max(0.05, Math.min(50, zoom * Math.pow(1.1, Math.max(-3, Math.min(3, -e.deltaY / 100)))));
    place(); render();
  }, {passive: false});
  window.addEventListener("resize", () => {
    renderer.setSize(window.innerWidth, window.innerHeight);
    place(); render();
  });
  if (params.get("ui") === "0") document.getElementById("note").className = "hidden";
  render();
  Object.assign(state, {ready: true, renderer, scene, camera, model, materials,
                        three: THREE.REVISION, extension: gltf.parser.json.extensions,
                        setLight: (az, el) => { setLight(az, el); render(); },
                        setView: (y, p, z) => { yaw = y; pitch = p; zoom = z || 1; turn(); place(); render(); }});
}

main().catch((err) => {
  state.error = String(err && err.message || err);
  console.error(err);
});
