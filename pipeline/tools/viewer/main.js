// The offline viewer of a cache (`blobflow view`): plays the frames of NAME.glb with three.js
// (GLTFLoader, DRACOLoader, OrbitControls), bundled by esbuild into one classic script, since a
// page opened from file:// may neither import ES modules nor fetch files beside it. Its data
// come in classic scripts as well: data.js sets window.BLOBFLOW_DATA (the frames, their creature
// states, the camera), draco.js window.BLOBFLOW_DRACO (the decoder), and frames/FRAME.js calls
// blobflowFrame(FRAME, base64) with that frame's still .glb. Frame scripts are added to the page
// as frames are shown (and a few ahead while playing), and only the last kKeptFrames decoded
// frames are kept, so a shot of any length plays in bounded memory. The page loads nothing but
// these files. window.blobflowViewer reports its state to tests.
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { DRACOLoader } from 'three/examples/jsm/loaders/DRACOLoader.js';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const data = window.BLOBFLOW_DATA;
const draco = window.BLOBFLOW_DRACO;
const status = { ready: false, error: null, frame: data.frames.start, rendered: 0, shown: 0 };
window.blobflowViewer = status;

function bytesOf(base64) {
  const text = atob(base64);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
  return bytes.buffer;
}

// The decoder from draco.js instead of files beside the page.
class EmbeddedDracoLoader extends DRACOLoader {
  _loadLibrary(url, responseType) {
    return Promise.resolve(responseType === 'arraybuffer' ? bytesOf(draco.wasm) : draco.js);
  }
}

const canvas = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
const scene = new THREE.Scene();
scene.background = new THREE.Color().setRGB(data.background[0] / 255, data.background[1] / 255,
                                            data.background[2] / 255, THREE.SRGBColorSpace);
scene.add(new THREE.HemisphereLight(0xffffff, 0x445566, 1.2));
const key = new THREE.DirectionalLight(0xffffff, 2.0);
scene.add(key, key.target);
const camera = new THREE.PerspectiveCamera(45, 1, 0.001, 1000);
const controls = new OrbitControls(camera, canvas);

// The camera of `blobflow preview`: orbiting the subject's box at the azimuth and elevation,
// near enough that its corners fit the picture with a 10 % margin.
function frameSubject() {
  const v = data.view;
  const az = THREE.MathUtils.degToRad(v.azimuth), el = THREE.MathUtils.degToRad(v.elevation);
  const view = new THREE.Vector3(Math.sin(az) * Math.cos(el), Math.sin(el), Math.cos(az) * Math.cos(el));
  const right = new THREE.Vector3(0, 1, 0).cross(view).normalize();
  const up = view.clone().cross(right);
  const target = new THREE.Vector3(...v.target);
  const aspect = canvas.clientWidth / Math.max(1, canvas.clientHeight);
  const tanX = Math.tan(THREE.MathUtils.degToRad(v.fov) / 2), tanY = tanX / aspect;
  let distance = 1e-6;
  for (let i = 0; i < 8; ++i) {
    const c = new THREE.Vector3(i & 1 ? v.box[1][0] : v.box[0][0], i & 2 ? v.box[1][1] : v.box[0][1],
                                i & 4 ? v.box[1][2] : v.box[0][2]).sub(target);
    distance = Math.max(distance, c.dot(view) + 1.1 * Math.abs(c.dot(right)) / tanX,
                        c.dot(view) + 1.1 * Math.abs(c.dot(up)) / tanY);
  }
  camera.fov = THREE.MathUtils.radToDeg(2 * Math.atan(tanY));
  camera.near = distance / 1000;
  camera.far = distance * 100;
  camera.position.copy(target).addScaledVector(view, distance);
  camera.updateProjectionMatrix();
  controls.target.copy(target);
  controls.update();
  key.target.position.copy(target);  // the key light shines at the subject
}

function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
}

const slider = document.getElementById('frame');
const label = document.getElementById('label');
const play = document.getElementById('play');
const table = document.getElementById('state');
slider.min = data.frames.start;
slider.max = data.frames.end;
const inCache = new Set(data.frames.list);
let playing = false, last = performance.now();

function showState(frame) {
  const state = data.states[String(frame)];
  label.textContent = 'frame ' + frame + (state ? ' \u00b7 ' + state.phase : '') +
                      (inCache.has(frame) ? '' : ' \u00b7 not in the cache');
  table.replaceChildren();
  if (!state) return;
  for (const [k, value] of Object.entries(state)) {
    const row = table.insertRow();
    row.insertCell().textContent = k;
    row.insertCell().textContent = Array.isArray(value)
      ? value.map((x) => +x.toFixed(4)).join(', ')
      : typeof value === 'number' && !Number.isInteger(value) ? +value.toFixed(5) : String(value);
  }
}

// Decoded frames: frame -> Promise of its scene (null for a frame the cache lacks), the most
// recently used last. Enough for the frames read ahead and a short scrub back.
const kKeptFrames = 32;
const kAheadFrames = 8;  // read ahead while playing: Draco decodes while earlier frames show
const frames = new Map();
const kept = new Set();  // the decoded scenes in `frames`
const arriving = new Map();  // frame -> resolve, until its script has called blobflowFrame
window.blobflowFrame = (frame, base64) => {
  const resolve = arriving.get(frame);
  arriving.delete(frame);
  if (resolve) resolve(base64);
};

function dispose(object) {
  object.traverse((o) => {
    if (o.geometry) o.geometry.dispose();
    if (o.material) o.material.dispose();
  });
}

function loadFrame(frame) {
  if (frames.has(frame)) {
    const p = frames.get(frame);
    frames.delete(frame);  // used again: to the end of the order
    frames.set(frame, p);
    return p;
  }
  const p = !inCache.has(frame) ? Promise.resolve(null) : new Promise((resolve, reject) => {
    arriving.set(frame, resolve);
    const script = document.createElement('script');
    script.src = 'frames/' + frame + '.js';
    script.onerror = () => reject(new Error('cannot load ' + script.src));
    script.onload = () => script.remove();  // its text is garbage once it has run
    document.head.appendChild(script);
  }).then((base64) => new Promise((resolve, reject) => {
    loader.parse(bytesOf(base64), '', (gltf) => {
      kept.add(gltf.scene);
      resolve(gltf.scene);
    }, reject);
  }));
  frames.set(frame, p);
  for (const [f, old] of frames) {  // the least recently used, never the shown one
    if (frames.size <= kKeptFrames) break;
    if (f === status.frame) continue;
    frames.delete(f);
    old.then((object) => {
      if (!object) return;
      kept.delete(object);
      if (object !== shown) dispose(object);  // the shown one when it is replaced
    }, () => {});
  }
  return p;
}

let shown = null;  // the scene of the frame on the canvas
function fail(error) {
  status.error = String(error && error.message ? error.message : error);
  label.textContent = 'cannot load frame ' + status.frame + ' of ' + data.name + '.glb: ' +
                      status.error;
}

// Shows a frame once it is decoded (a later call wins); resolves when it is on the canvas.
async function setFrame(frame) {
  frame = Math.min(data.frames.end, Math.max(data.frames.start, Math.round(frame)));
  status.frame = frame;
  slider.value = frame;
  showState(frame);
  let object;
  try {
    object = await loadFrame(frame);
  } catch (error) {
    fail(error);
    return;
  }
  if (status.frame !== frame) return;  // another frame was asked for meanwhile
  if (shown && shown !== object) {
    scene.remove(shown);
    if (!kept.has(shown)) dispose(shown);  // evicted while it was on the canvas
  }
  if (object && object !== shown) scene.add(object);
  shown = object;
  status.shown += 1;
  // The shown frame's materials as three.js made them (for tests): a translucent part's
  // KHR_materials_transmission and _volume make a MeshPhysicalMaterial.
  status.materials = [];
  if (object)
    object.traverse((o) => {
      if (!o.isMesh) return;
      const m = o.material;
      status.materials.push({ name: m.name, type: m.type, roughness: m.roughness,
                              transmission: m.transmission || 0, thickness: m.thickness || 0,
                              ior: m.ior || 0 });
    });
  render();
}
status.setFrame = setFrame;
function render() {
  // From above and behind the camera, as the preview's key light.
  const distance = camera.position.distanceTo(controls.target);
  key.position.copy(camera.position).add(new THREE.Vector3(0, 0.6 * distance, 0));
  renderer.render(scene, camera);
  status.rendered += 1;
}

// Playing: the next frame once a frame's time has passed and it is decoded (a frame that is late
// delays the next rather than being skipped), looping; a few frames ahead are read meanwhile.
let waiting = false;
function tick(now) {
  if (playing && !waiting && now - last >= 1000 / data.fps) {
    last = now;
    const next = status.frame >= data.frames.end ? data.frames.start : status.frame + 1;
    waiting = true;
    setFrame(next).finally(() => { waiting = false; });
    for (let k = 1; k <= kAheadFrames; ++k) {
      const ahead = next + k;
      if (ahead <= data.frames.end) loadFrame(ahead).catch(() => {});
    }
  }
  requestAnimationFrame(tick);
}

play.addEventListener('click', () => {
  playing = !playing;
  last = performance.now();
  play.textContent = playing ? 'pause' : 'play';
});
slider.addEventListener('input', () => setFrame(+slider.value));
controls.addEventListener('change', render);
window.addEventListener('resize', () => { resize(); render(); });

const loader = new GLTFLoader();
const dracoLoader = new EmbeddedDracoLoader();
dracoLoader.setWorkerLimit(2);  // two frames decode at once while playing
loader.setDRACOLoader(dracoLoader);
resize();
frameSubject();
setFrame(data.frames.start).then(() => {
  if (status.error) return;
  status.ready = true;
  status.readyMs = performance.now();  // since the page's navigation began
  requestAnimationFrame(tick);
});
