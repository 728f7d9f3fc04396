// The report's 3D assembly viewer (bundled into ../viewer.bundle.js by `make viewer`).
//
// Every <script type="application/x-pdw-glb-base64" data-viewer="ID"> of the page holds a
// binary glTF (base64); the viewer parses it (no request: GLTFLoader.parse of the bytes),
// draws it into the element ID with orbit controls and shows the name, mass and mass
// source of the part under the pointer (hover or click) from the nodes' glTF extras
// (three's userData). The GLB follows glTF's conventions: metres, +Y up.
//
// For tests the container's data attributes say what happened: data-state "rendered" or
// "error", data-meshes (meshes drawn), data-lit-pixels (pixels of the first frame that
// differ from the background), data-error (the message).
import {
  AmbientLight, Box3, DirectionalLight, HemisphereLight, MeshStandardMaterial,
  PerspectiveCamera, Raycaster, Scene, Vector2, Vector3, WebGLRenderer,
} from "three";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";

const BACKGROUND = 0xf7f7f7;
// colours by segment, as the report's figures: outer leg blue, inner leg orange, hip grey
const SEGMENT_COLOURS = { outer: 0x1f77b4, inner: 0xff7f0e, hip: 0x8c8c8c };
const HIGHLIGHT = 0x333333;
// the initial view direction (from the target to the camera): a 3/4 view from the front
// left and above, in glTF axes (x forward, y up, z the robot's right)
const VIEW_DIRECTION = new Vector3(1.0, 0.55, -1.25).normalize();

function decodeBase64(text) {
  const bin = atob(text.replace(/\s+/g, ""));
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return bytes.buffer;
}

function fail(container, err) {
  const message = err && err.message ? err.message : String(err);
  container.dataset.state = "error";
  container.dataset.error = message;
  const note = container.querySelector(".pdw-viewer-tip");
  if (note) { note.hidden = false; note.textContent = "3D view failed: " + message; }
  console.error("pdw viewer: " + message);
}

function partInfo(object) {
  for (let o = object; o; o = o.parent) {
    if (o.userData && o.userData.part !== undefined) return { name: o.name, data: o.userData };
  }
  return null;
}

function colourOf(segment) {
  const s = String(segment || "");
  if (s.startsWith("outer")) return SEGMENT_COLOURS.outer;
  if (s.startsWith("inner")) return SEGMENT_COLOURS.inner;
  return SEGMENT_COLOURS.hip;
}

function describe(info) {
  const d = info.data;
  const mass = typeof d.mass_g === "number" ? d.mass_g.toFixed(1) + " g" : "mass unknown";
  const copies = typeof d.quantity === "number" && d.quantity > 1 ? " each, \u00d7" + d.quantity : "";
  return info.name + " \u2014 " + mass + copies + " (" + (d.mass_source || "source unknown") + ")";
}

function litPixels(renderer) {
  const gl = renderer.getContext();
  const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
  const px = new Uint8Array(w * h * 4);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
  // the clear colour reaches the canvas as the sRGB bytes of BACKGROUND
  const r0 = (BACKGROUND >> 16) & 255, g0 = (BACKGROUND >> 8) & 255, b0 = BACKGROUND & 255;
  let n = 0;
  for (let i = 0; i < px.length; i += 4) {
    if (Math.abs(px[i] - r0) + Math.abs(px[i + 1] - g0) + Math.abs(px[i + 2] - b0) > 12) n++;
  }
  return n;
}

function show(container, gltf) {
  const width = container.clientWidth || 800, height = container.clientHeight || 520;
  const renderer = new WebGLRenderer({ antialias: true });
  renderer.setPixelRatio(1);
  renderer.setSize(width, height);
  renderer.setClearColor(BACKGROUND, 1);
  container.prepend(renderer.domElement);

  const scene = new Scene();
  scene.add(gltf.scene);
  const meshes = [];
  gltf.scene.traverse((o) => {
    if (o.isMesh) {
      const info = partInfo(o);
      o.material = new MeshStandardMaterial({
        color: colourOf(info && info.data.segment), roughness: 0.75, metalness: 0.05,
      });
      meshes.push(o);
    }
  });
  scene.add(new HemisphereLight(0xffffff, 0x777777, 1.6));
  scene.add(new AmbientLight(0xffffff, 0.35));

  const box = new Box3().setFromObject(gltf.scene);
  const centre = box.getCenter(new Vector3());
  const radius = Math.max(box.getSize(new Vector3()).length() / 2, 1e-3);
  const camera = new PerspectiveCamera(35, width / height, radius / 100, radius * 100);
  const distance = radius / Math.sin((camera.fov * Math.PI) / 360) * 1.05;
  camera.position.copy(centre).addScaledVector(VIEW_DIRECTION, distance);
  camera.lookAt(centre);
  const key = new DirectionalLight(0xffffff, 1.8);
  key.position.copy(VIEW_DIRECTION).multiplyScalar(distance).add(new Vector3(0, radius, 0));
  camera.add(key);
  scene.add(camera);

  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(centre);
  controls.update();
  const draw = () => renderer.render(scene, camera);
  controls.addEventListener("change", draw);

  const tip = container.querySelector(".pdw-viewer-tip");
  const ray = new Raycaster();
  const pointer = new Vector2();
  let lit = null, pinned = null;
  const pick = (event) => {
    const rect = renderer.domElement.getBoundingClientRect();
    pointer.set(((event.clientX - rect.left) / rect.width) * 2 - 1,
                -((event.clientY - rect.top) / rect.height) * 2 + 1);
    ray.setFromCamera(pointer, camera);
    const hit = ray.intersectObjects(meshes, false)[0];
    return hit ? hit.object : null;
  };
  const highlight = (mesh) => {
    if (lit === mesh) return;
    if (lit) lit.material.emissive.setHex(0x000000);
    lit = mesh;
    if (lit) lit.material.emissive.setHex(HIGHLIGHT);
    draw();
  };
  const tell = (mesh) => {
    const info = mesh && partInfo(mesh);
    if (tip) {
      tip.hidden = !info;
      tip.textContent = info ? describe(info) : "";
    }
    container.dataset.selected = info ? info.name : "";
  };
  renderer.domElement.addEventListener("pointermove", (e) => {
    if (pinned) return;
    const mesh = pick(e);
    highlight(mesh);
    tell(mesh);
  });
  renderer.domElement.addEventListener("click", (e) => {
    const mesh = pick(e);
    pinned = mesh;
    highlight(mesh);
    tell(mesh);
  });

  draw();
  container.dataset.meshes = String(meshes.length);
  container.dataset.litPixels = String(litPixels(renderer));
  container.dataset.state = "rendered";
}

function start(holder) {
  const container = document.getElementById(holder.dataset.viewer);
  if (!container) { console.error("pdw viewer: no element " + holder.dataset.viewer); return; }
  try {
    const loader = new GLTFLoader();
    loader.parse(decodeBase64(holder.textContent), "", (gltf) => {
      try { show(container, gltf); } catch (err) { fail(container, err); }
    }, (err) => fail(container, err));
  } catch (err) {
    fail(container, err);
  }
}

function startAll() {
  document.querySelectorAll('script[type="application/x-pdw-glb-base64"]').forEach(start);
}

if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", startAll);
else startAll();
