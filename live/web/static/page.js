// live-motion's page: the daemon's frames (live/web/protocol.py) on three-vrm avatars.
// URL parameters: bg=transparent|RRGGBB|chroma (default transparent), frame=full|upper|close,
// hud=1, record=N (keep the tracked bones of the last N frames for automation).
// The stream's rows are the VMC stream's, so they are applied as docs/RECEIVERS.md
// says for any VMC receiver (as tests/support/three_vrm/www/peer.js does).
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { VRMLoaderPlugin, VRMUtils } from '@pixiv/three-vrm';

const params = new URLSearchParams(location.search);
const TRACKED = ['hips', 'head', 'rightUpperArm', 'rightHand', 'leftHand'];
const SPACING = 0.8;                  // metres between performers, side by side
const HEADER = 16;                    // u8 kind, u8 performer, u16 rows, u32 seq, f64 t
const RECORD = Math.max(0, Math.min(100000, parseInt(params.get('record') || '0', 10) || 0));
// framing presets: the band of heights shown, from the first avatar's rest pose
const FRAMING = {
  full: (b) => [-0.05, b.head + 0.28],
  upper: (b) => [b.hips - 0.1, b.head + 0.22],
  close: (b) => [b.head - 0.32, b.head + 0.2],
};
const CHROMA = { chroma: '00ff00', green: '00ff00', blue: '0000ff', magenta: 'ff00ff' };

const state = window.liveMotion = {
  ready: false, connected: false, frames: 0, fps: 0, dropped: 0, reconnects: 0, errors: [],
  avatars: [], bones: {}, samples: [], framing: 'full', background: 'transparent',
};
window.addEventListener('error', (e) => state.errors.push(String(e.message || e)));
window.addEventListener('unhandledrejection', (e) => state.errors.push(String(e.reason)));

// ---- renderer and scene ----
const renderer = new THREE.WebGLRenderer({ antialias: true, alpha: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setSize(window.innerWidth, window.innerHeight);
const bg = (params.get('bg') || 'transparent').replace(/^#/, '').toLowerCase();
const hex = CHROMA[bg] || bg;
if (/^[0-9a-f]{6}$/.test(hex)) {
  renderer.setClearColor(new THREE.Color('#' + hex), 1);
  state.background = '#' + hex;
} else {
  renderer.setClearColor(0x000000, 0);          // alpha 0 outside the avatar (OBS)
}
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.add(new THREE.AmbientLight(0xffffff, 1.5));
const light = new THREE.DirectionalLight(0xffffff, 1.5);
light.position.set(1, 2, 3);
scene.add(light);
const camera = new THREE.PerspectiveCamera(30, window.innerWidth / window.innerHeight, 0.05, 50);
const framing = FRAMING[params.get('frame')] ? params.get('frame') : 'full';
state.framing = framing;

// ---- avatars ----
const loader = new GLTFLoader().register((parser) => new VRMLoaderPlugin(parser));
let performers = [];        // {vrm, nodes, hips, hipsRest, Q, P, last, blinkAt}
let helloKey = null;

async function load(show) {
  const loaded = await Promise.all(show.performers.map(async (p, i) => {
    const gltf = await loader.loadAsync(p.vrm);
    const vrm = gltf.userData.vrm;
    const v0 = vrm.meta.metaVersion === '0';
    VRMUtils.removeUnnecessaryVertices(gltf.scene);
    VRMUtils.rotateVRM0(vrm);                       // every avatar faces +Z, the camera
    vrm.scene.position.x = (i - (show.performers.length - 1) / 2) * SPACING;
    scene.add(vrm.scene);
    const hips = vrm.humanoid.getNormalizedBoneNode('hips');
    return {
      name: p.name, vrm, v0, hips, hipsRest: hips.position.clone(),
      // docs/RECEIVERS.md: the stream (Unity axes) -> this VRM's normalized bones
      Q: v0 ? [-1, -1, 1, 1] : [1, -1, -1, 1], P: v0 ? [1, 1, -1] : [-1, 1, 1],
      nodes: p.bones.map((b) => vrm.humanoid.getNormalizedBoneNode(b[0].toLowerCase() + b.slice(1))),
      last: performance.now(), blinkAt: performance.now() + 2000 + 3000 * Math.random(),
      frames: 0, seq: 0,
    };
  }));
  performers = loaded;
  state.avatars = loaded.map((p) => ({ name: p.name, metaVersion: p.vrm.meta.metaVersion }));
  frame();
  state.ready = true;
}

function restHeights(p) {
  p.vrm.scene.updateMatrixWorld(true);
  const y = (b) => p.vrm.humanoid.getNormalizedBoneNode(b).getWorldPosition(new THREE.Vector3()).y;
  return { head: y('head'), hips: y('hips') };
}

function frame() {
  const w = window.innerWidth, h = window.innerHeight;
  renderer.setSize(w, h);
  camera.aspect = w / h;
  if (performers.length) {
    const [lo, hi] = FRAMING[framing](restHeights(performers[0]));
    const wide = performers.length * SPACING + 0.2;
    const tan = Math.tan(THREE.MathUtils.degToRad(camera.fov / 2));
    const dist = Math.max((hi - lo) / 2 / tan, wide / 2 / (tan * camera.aspect));
    camera.position.set(0, (lo + hi) / 2, dist);
    camera.lookAt(0, (lo + hi) / 2, 0);
  }
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', frame);

// the tracked bones of one avatar, in its own glTF axes (its scene's frame)
function tracked(p) {
  const out = {};
  for (const b of TRACKED) {
    const node = p.vrm.humanoid.getRawBoneNode(b);
    if (!node) continue;
    const v = p.vrm.scene.worldToLocal(node.getWorldPosition(new THREE.Vector3()));
    out[b] = [v.x, v.y, v.z];
  }
  return out;
}
Object.defineProperty(state, 'bones', {
  get: () => Object.fromEntries(performers.map((p, i) => [i, tracked(p)])),
});

function blink(p, now) {
  const em = p.vrm.expressionManager;
  if (!em || p.face) return;                       // the stream's face blinks instead
  const k = (now - p.blinkAt) / 150;               // 150 ms a blink
  em.setValue('blink', k >= 0 && k <= 1 ? Math.sin(Math.PI * k) : 0);
  if (k > 1) p.blinkAt = now + 2000 + 4000 * Math.random();
}

// the frame's face (live/web/protocol.py): blink joy fun sorrow, then the eyes' yaw and pitch
const FACE_NAMES = ['blink', 'happy', 'relaxed', 'sad'];   // VRM 1.0 names; three-vrm maps VRM 0's
function face(p, view, at) {
  p.face = true;
  const em = p.vrm.expressionManager;
  if (em) FACE_NAMES.forEach((n, i) => em.setValue(n, view.getFloat32(at + 4 * i)));
  if (p.vrm.lookAt) {                              // bone or expression eyes alike
    p.vrm.lookAt.target = null;
    p.vrm.lookAt.yaw = view.getFloat32(at + 16);
    p.vrm.lookAt.pitch = view.getFloat32(at + 20);
  }
  state.face = Object.fromEntries(FACE_NAMES.map((n) => [n, em ? em.getValue(n) : null]));
}

function apply(data) {
  const view = new DataView(data);
  if (view.getUint8(0) !== 1) return;
  const p = performers[view.getUint8(1)];
  if (!p) return;
  const rows = view.getUint16(2);
  const seq = view.getUint32(4);
  const t = view.getFloat64(8);
  if (p.seq && seq > p.seq + 1) state.dropped += seq - p.seq - 1;
  p.seq = seq;
  const { Q, P } = p;
  let at = HEADER;
  p.hips.position.set(p.hipsRest.x + P[0] * view.getFloat32(at),
                      p.hipsRest.y + P[1] * view.getFloat32(at + 4),
                      p.hipsRest.z + P[2] * view.getFloat32(at + 8));
  for (let r = 1; r < rows; r++) {
    at += 28;
    const node = p.nodes[r - 1];
    if (node) {
      node.quaternion.set(Q[0] * view.getFloat32(at + 12), Q[1] * view.getFloat32(at + 16),
                          Q[2] * view.getFloat32(at + 20), view.getFloat32(at + 24));
    }
  }
  at += 28;
  if (view.byteLength >= at + 24) face(p, view, at);
  const now = performance.now();
  blink(p, now);
  p.vrm.update(Math.min(0.1, (now - p.last) / 1000));   // copies to the raw bones; springs
  p.last = now;
  p.frames++;
  state.frames++;
  applied.push(now);
  if (RECORD) {
    p.vrm.scene.updateMatrixWorld(true);
    state.samples.push({ p: view.getUint8(1), seq, t, at: tracked(p) });
    if (state.samples.length > RECORD) state.samples.shift();
  }
}

// frames applied over the last second, per performer
const applied = [];
setInterval(() => {
  const now = performance.now();
  while (applied.length && applied[0] < now - 1000) applied.shift();
  state.fps = performers.length ? applied.length / performers.length : 0;
}, 250);

// ---- the WebSocket, resumed after any loss ----
let backoff = 250;
let socket = null;
state.reconnect = () => socket && socket.close();   // for automation: drop the link, resume
function connect() {
  const ws = socket = new WebSocket(`${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws`);
  ws.binaryType = 'arraybuffer';
  ws.onmessage = async (ev) => {
    if (typeof ev.data === 'string') {
      const hello = JSON.parse(ev.data);
      const key = JSON.stringify(hello.performers);
      if (helloKey !== null && key !== helloKey) { location.reload(); return; }  // another show
      if (helloKey === null) { helloKey = key; await load(hello); }
      state.connected = true;
      backoff = 250;
      return;
    }
    if (state.ready) apply(ev.data);
  };
  ws.onclose = () => {
    if (state.connected) state.reconnects++;
    state.connected = false;
    setTimeout(connect, backoff);
    backoff = Math.min(5000, backoff * 2);
  };
}
connect();

// ---- drawing ----
const hud = document.getElementById('hud');
if (params.get('hud') === '1') hud.style.display = 'block';
let hudAt = 0;
renderer.setAnimationLoop((now) => {
  for (const p of performers) {                 // no stream: springs and blinks go on
    if (now - p.last > 100) { blink(p, now); p.vrm.update(Math.min(0.1, (now - p.last) / 1000)); p.last = now; }
  }
  renderer.render(scene, camera);
  if (hud.style.display === 'block' && now - hudAt > 250) {
    hudAt = now;
    hud.textContent = `${state.connected ? 'connected' : 'waiting for the daemon'}  ` +
      `${state.fps.toFixed(1)} fps  ${state.frames} frames  ${state.dropped} dropped\n` +
      performers.map((p) => `${p.name}: VRM ${p.vrm.meta.metaVersion}`).join('  ');
  }
});
