// A VMC receiver in three.js + three-vrm, applying the stream as
// docs/RECEIVERS.md says; it reports bone world positions to the test.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { VRMLoaderPlugin } from '@pixiv/three-vrm';

const params = new URLSearchParams(location.search);
const post = (path, body) => fetch(path, { method: 'POST', body: JSON.stringify(body) });
window.onerror = (msg) => post('/error', { msg: String(msg) });

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setSize(480, 640);
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.add(new THREE.AmbientLight(0xffffff, 1.5));
const light = new THREE.DirectionalLight(0xffffff, 1.5);
light.position.set(1, 2, 3);
scene.add(light);

// ---- OSC 1.0 decoding (bundles flattened) ----
function str(view, at) {
  let end = at;
  while (view.getUint8(end) !== 0) end++;
  const s = new TextDecoder().decode(new Uint8Array(view.buffer, view.byteOffset + at, end - at));
  return [s, (end + 4) & ~3];
}
function decode(view, out) {
  const [head] = str(view, 0);
  if (head === '#bundle') {
    let at = 16;
    while (at < view.byteLength) {
      const size = view.getInt32(at);
      decode(new DataView(view.buffer, view.byteOffset + at + 4, size), out);
      at += 4 + size;
    }
    return out;
  }
  let [address, at] = str(view, 0);
  let tags;
  [tags, at] = str(view, at);
  const args = [];
  for (const t of tags.slice(1)) {
    if (t === 'f') { args.push(view.getFloat32(at)); at += 4; }
    else if (t === 'i') { args.push(view.getInt32(at)); at += 4; }
    else if (t === 's') { const [s, next] = str(view, at); args.push(s); at = next; }
    else throw new Error('OSC tag ' + t);
  }
  out.push([address, args]);
  return out;
}

const gltf = await new GLTFLoader().register((p) => new VRMLoaderPlugin(p)).loadAsync(params.get('vrm'));
const vrm = gltf.userData.vrm;
scene.add(vrm.scene);
const v0 = vrm.meta.metaVersion === '0';
// docs/RECEIVERS.md: stream (Unity axes) -> this VRM's normalized bones
const Q = v0 ? [-1, -1, 1, 1] : [1, -1, -1, 1];
const P = v0 ? [1, 1, -1] : [-1, 1, 1];
const hips = vrm.humanoid.getNormalizedBoneNode('hips');
const hipsRest = hips.position.clone();

const cameraFor = (side) => {
  const cam = new THREE.PerspectiveCamera(30, 480 / 640, 0.1, 20);
  // the avatar's front is +Z for VRM 1.0 and -Z for VRM 0.x
  const front = v0 ? -1 : 1;
  if (side) cam.position.set(-front * 4.0, 0.9, 0); else cam.position.set(0, 0.9, front * 4.0);
  cam.lookAt(0, 0.8, 0);
  return cam;
};
const tracked = ['rightUpperArm', 'rightHand', 'leftHand', 'head'];
// docs/RECEIVERS.md: Blend/Val's VRM 0.x names -> three-vrm's (VRM 1.0's, for either version)
const V1_NAME = { blink: 'blink', blink_l: 'blinkLeft', blink_r: 'blinkRight', joy: 'happy',
  angry: 'angry', sorrow: 'sad', fun: 'relaxed', a: 'aa', i: 'ih', u: 'ou', e: 'ee', o: 'oh' };
const reported = ['blink', 'happy', 'sad', 'relaxed'];
const headTop = new THREE.Vector3(0, 0.2, 0);   // 20 cm above the head, on its normalized bone
const frames = [];
let decodeErrors = 0;
let count = 0;
let last = performance.now();
renderer.setClearColor(0x303030);

function apply(messages) {
  let t = null;
  for (const [address, args] of messages) {
    if (address === '/VMC/Ext/T') t = args[0];
    else if (address === '/VMC/Ext/Bone/Pos') {
      const name = args[0][0].toLowerCase() + args[0].slice(1);
      const node = vrm.humanoid.getNormalizedBoneNode(name);
      if (node) node.quaternion.set(Q[0] * args[4], Q[1] * args[5], Q[2] * args[6], args[7]);
    } else if (address === '/VMC/Ext/Root/Pos') {
      hips.position.set(hipsRest.x + P[0] * args[1], hipsRest.y + P[1] * args[2],
                        hipsRest.z + P[2] * args[3]);
    } else if (address === '/VMC/Ext/Blend/Val') {
      vrm.expressionManager.setValue(V1_NAME[args[0].toLowerCase()] ?? args[0], args[1]);
    } else if (address === '/VMC/Ext/Blend/Apply') {
      const now = performance.now();
      vrm.update((now - last) / 1000);
      last = now;
      vrm.scene.updateMatrixWorld(true);
      const at = {};
      for (const b of tracked) {
        const p = vrm.humanoid.getRawBoneNode(b).getWorldPosition(new THREE.Vector3());
        at[b] = [p.x, p.y, p.z];
      }
      const top = vrm.humanoid.getNormalizedBoneNode('head').localToWorld(headTop.clone());
      at.headTop = [top.x, top.y, top.z];
      const expr = {};
      for (const name of reported) expr[name] = vrm.expressionManager.getValue(name);
      frames.push({ n: count++, t, at, expr });
    }
  }
}

const ws = new WebSocket(`ws://${location.host}/ws`);
ws.binaryType = 'arraybuffer';
let pending = [];
ws.onmessage = (ev) => {
  try { pending = decode(new DataView(ev.data), pending); } catch (e) { decodeErrors++; pending = []; return; }
  if (pending.some(([a]) => a === '/VMC/Ext/Blend/Apply')) { apply(pending); pending = []; }
};
window.report = async () => {
  const shots = {};
  for (const [label, side] of [['front', false], ['side', true]]) {
    renderer.render(scene, cameraFor(side));
    shots[label] = renderer.domElement.toDataURL('image/png');
  }
  await post('/result', { metaVersion: vrm.meta.metaVersion, frames, decodeErrors, shots });
};
ws.onopen = () => post('/ready', { metaVersion: vrm.meta.metaVersion });
ws.onclose = () => window.report();
