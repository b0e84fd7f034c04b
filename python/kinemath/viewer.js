// The motion viewer page of kinemath.viewer. Reads the clips from the JSON block
// #km-data (joint positions from kinemath's forward kinematics, float32 base64),
// draws each clip as spheres (joints) and cylinders (bones) with three.js, and plays
// them on one timeline. window.kinemathViewer is the page's programmatic interface.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

const scriptStartMs = performance.now(); // after three.js is parsed and evaluated
const data = JSON.parse(document.getElementById("km-data").textContent);
const $ = (id) => document.getElementById(id);

// ------------------------------------------------------------------ clip data

function decodeFloat32(b64) {
  const text = atob(b64);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
  if (new Uint8Array(new Uint16Array([1]).buffer)[0] === 1) return new Float32Array(bytes.buffer);
  const view = new DataView(bytes.buffer);
  const out = new Float32Array(bytes.length / 4);
  for (let i = 0; i < out.length; i++) out[i] = view.getFloat32(4 * i, true);
  return out;
}

// The file's up axis becomes three.js's y by a cyclic permutation of the axes (a
// rotation, so the character is never mirrored): three axis i shows data axis
// (i + k - 1) mod 3, where k is the index of the up axis.
const upIndex = "xyz".indexOf(data.up);
const axisOf = [0, 1, 2].map((i) => (i + upIndex + 2) % 3);

const clips = data.clips.map((c) => {
  const raw = decodeFloat32(c.positions);
  const n = c.frames * c.joints;
  const pos = new Float32Array(3 * n);
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (let p = 0; p < n; p++) {
    for (let i = 0; i < 3; i++) {
      const v = raw[3 * p + axisOf[i]];
      pos[3 * p + i] = v;
      if (v < lo[i]) lo[i] = v;
      if (v > hi[i]) hi[i] = v;
    }
  }
  let top = -Infinity;
  let bottom = Infinity;
  for (let j = 0; j < c.joints; j++) {
    top = Math.max(top, pos[3 * j + 1]);
    bottom = Math.min(bottom, pos[3 * j + 1]);
  }
  const dt = c.frameTime > 0 ? c.frameTime * c.step : 1 / 30;
  return { ...c, pos, lo, hi, height: Math.max(top - bottom, 1e-6), dt, offset: [0, 0, 0] };
});

// Side by side: each clip's box starts past the previous one along x.
if (data.layout === "side") {
  let cursor = 0;
  clips.forEach((c, n) => {
    const gap = 0.5 * c.height;
    c.offset[0] = n === 0 ? 0 : cursor + gap - c.lo[0];
    cursor = c.offset[0] + c.hi[0];
  });
}
const lo = [0, 1, 2].map((i) => Math.min(...clips.map((c) => c.lo[i] + c.offset[i])));
const hi = [0, 1, 2].map((i) => Math.max(...clips.map((c) => c.hi[i] + c.offset[i])));
const height = Math.max(...clips.map((c) => c.height));

// One timeline in seconds; the slider steps at the highest frame rate of the clips.
const rate = Math.max(...clips.map((c) => 1 / c.dt));
const duration = Math.max(...clips.map((c) => (c.frames - 1) * c.dt));
const frameCount = Math.round(duration * rate) + 1;

// ------------------------------------------------------------------ the scene

const view = $("km-view");
let renderer;
try {
  renderer = new THREE.WebGLRenderer({ antialias: true });
} catch (e) {
  view.textContent = "This browser cannot draw WebGL, which the viewer needs.";
  throw e;
}
renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
view.appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf3f4f6);
scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(0.4, 1, 0.7);
scene.add(sun);

function niceStep(x) {
  const p = Math.pow(10, Math.floor(Math.log10(x)));
  const m = x / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}
const floor = lo[1];
const cell = niceStep(height / 4);
const span = Math.max(hi[0] - lo[0], hi[2] - lo[2]) + 2 * height;
const cells = Math.min(400, 2 * Math.ceil(span / cell / 2));
const grid = new THREE.GridHelper(cells * cell, cells, 0x9aa0aa, 0xd3d6db);
grid.position.set(Math.round((lo[0] + hi[0]) / 2 / cell) * cell, floor, Math.round((lo[2] + hi[2]) / 2 / cell) * cell);
scene.add(grid);

const radius = 0.022 * height;
const sphere = new THREE.SphereGeometry(1, 16, 12);
const cylinder = new THREE.CylinderGeometry(1, 1, 1, 12, 1);
cylinder.translate(0, 0.5, 0);

clips.forEach((c) => {
  const colour = new THREE.Color(c.color);
  c.bones = [];
  c.parents.forEach((p, j) => {
    if (p >= 0) c.bones.push([p, j]);
  });
  c.jointMesh = new THREE.InstancedMesh(sphere, new THREE.MeshLambertMaterial({ color: colour }), c.joints);
  c.boneMesh = new THREE.InstancedMesh(
    cylinder,
    new THREE.MeshLambertMaterial({ color: colour.clone().lerp(new THREE.Color(0xffffff), 0.25) }),
    Math.max(c.bones.length, 1),
  );
  c.boneMesh.count = c.bones.length;
  for (const mesh of [c.jointMesh, c.boneMesh]) {
    mesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    mesh.frustumCulled = false;
    scene.add(mesh);
  }
});

const marker = new THREE.Mesh(
  sphere,
  new THREE.MeshBasicMaterial({ color: 0xffc400, transparent: true, opacity: 0.7, depthTest: false }),
);
marker.renderOrder = 1;
marker.visible = false;
scene.add(marker);

const camera = new THREE.PerspectiveCamera(40, 1, 1, 2);
const controls = new OrbitControls(camera, renderer.domElement);
const centre = new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2);
const extent = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2 + radius;
const distance = (0.9 * extent) / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2));
camera.near = distance / 200;
camera.far = distance * 200;
camera.position.copy(centre).add(new THREE.Vector3(0.55, 0.4, 1).normalize().multiplyScalar(distance));
controls.target.copy(centre);
controls.update();
camera.updateProjectionMatrix();

// ------------------------------------------------------------------ state

let time = 0;
let playing = false;
let speed = 1;
let dirty = true;
let hovered = null; // {clip, joint}
let pinned = null;
let follow = false;
let followFrom = null;

function clipFrame(n, t = time) {
  const c = clips[n];
  return Math.min(c.frames - 1, Math.round(t / c.dt));
}
function currentFrame() {
  return Math.min(frameCount - 1, Math.floor(time * rate + 1e-6));
}
function joint(n, j, out = new THREE.Vector3()) {
  const c = clips[n];
  const k = 3 * (clipFrame(n) * c.joints + j);
  return out.set(c.pos[k] + c.offset[0], c.pos[k + 1] + c.offset[1], c.pos[k + 2] + c.offset[2]);
}

const _m = new THREE.Matrix4();
const _q = new THREE.Quaternion();
const _s = new THREE.Vector3();
const _a = new THREE.Vector3();
const _b = new THREE.Vector3();
const _up = new THREE.Vector3(0, 1, 0);

function pose() {
  clips.forEach((c, n) => {
    _q.identity();
    _s.setScalar(radius);
    for (let j = 0; j < c.joints; j++) {
      c.jointMesh.setMatrixAt(j, _m.compose(joint(n, j, _a), _q, _s));
    }
    c.bones.forEach(([p, j], b) => {
      joint(n, p, _a);
      joint(n, j, _b).sub(_a);
      const length = _b.length();
      if (length > 0) _q.setFromUnitVectors(_up, _b.divideScalar(length));
      _s.set(0.45 * radius, length, 0.45 * radius);
      c.boneMesh.setMatrixAt(b, _m.compose(_a, _q, _s));
    });
    c.jointMesh.instanceMatrix.needsUpdate = true;
    c.boneMesh.instanceMatrix.needsUpdate = true;
  });
  const mark = pinned || hovered;
  marker.visible = mark !== null;
  if (mark) {
    joint(mark.clip, mark.joint, marker.position);
    marker.scale.setScalar(1.9 * radius);
  }
}

function followRoot() {
  if (!follow) return;
  const root = joint(0, 0);
  if (followFrom) {
    const dx = root.x - followFrom.x;
    const dz = root.z - followFrom.z;
    camera.position.x += dx;
    camera.position.z += dz;
    controls.target.x += dx;
    controls.target.z += dz;
    controls.update();
  }
  followFrom = root;
}

function draw() {
  followRoot();
  pose();
  renderer.render(scene, camera);
  updateLabels();
  dirty = false;
}

// ------------------------------------------------------------------ controls

const slider = $("km-slider");
const play = $("km-play");
const loop = $("km-loop");
slider.max = String(frameCount - 1);

function showTime() {
  const f = currentFrame();
  slider.value = String(f);
  $("km-time").textContent = `frame ${f} / ${frameCount - 1} \u00b7 ${time.toFixed(2)} s`;
}

function setFrame(f) {
  const n = Math.max(0, Math.min(frameCount - 1, Math.round(Number(f))));
  time = n / rate;
  showTime();
  draw();
  return n;
}

function setPlaying(on) {
  playing = on;
  if (on && currentFrame() >= frameCount - 1) time = 0;
  play.textContent = on ? "Pause" : "Play";
  play.setAttribute("aria-pressed", String(on));
}

play.addEventListener("click", () => setPlaying(!playing));
slider.addEventListener("input", () => {
  setPlaying(false);
  setFrame(slider.value);
});
$("km-speed").addEventListener("change", (e) => {
  speed = Number(e.target.value);
});
$("km-follow").addEventListener("change", (e) => {
  follow = e.target.checked;
  followFrom = null;
  dirty = true;
});
controls.addEventListener("change", () => {
  dirty = true;
});
window.addEventListener("keydown", (e) => {
  if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
  if (e.key === " ") {
    setPlaying(!playing);
    e.preventDefault();
  } else if (e.key === "ArrowRight" || e.key === "ArrowLeft") {
    setPlaying(false);
    setFrame(currentFrame() + (e.key === "ArrowRight" ? 1 : -1));
    e.preventDefault();
  }
});

// ------------------------------------------------------------------ joint names

const tip = $("km-tip");
const pin = $("km-pin");

function project(n, j) {
  const v = joint(n, j).project(camera);
  const r = renderer.domElement.getBoundingClientRect();
  return { x: r.left + ((v.x + 1) / 2) * r.width, y: r.top + ((1 - v.y) / 2) * r.height, depth: v.z };
}

function jointAt(x, y, within = 12) {
  let best = null;
  let bestDistance = within;
  clips.forEach((c, n) => {
    for (let j = 0; j < c.joints; j++) {
      const p = project(n, j);
      if (p.depth < -1 || p.depth > 1) continue;
      const d = Math.hypot(p.x - x, p.y - y);
      if (d < bestDistance) {
        bestDistance = d;
        best = { clip: n, joint: j };
      }
    }
  });
  return best;
}

function jointName(mark) {
  const c = clips[mark.clip];
  return clips.length > 1 ? `${c.names[mark.joint]} (${c.label})` : c.names[mark.joint];
}

function place(el, mark) {
  const p = project(mark.clip, mark.joint);
  const r = $("km-root").getBoundingClientRect();
  el.style.left = `${p.x - r.left + 12}px`;
  el.style.top = `${p.y - r.top - 28}px`;
}

function updateLabels() {
  tip.hidden = hovered === null;
  if (hovered) {
    tip.textContent = jointName(hovered);
    place(tip, hovered);
  }
  pin.hidden = pinned === null || (hovered !== null && hovered.clip === pinned.clip && hovered.joint === pinned.joint);
  if (pinned) {
    pin.textContent = jointName(pinned);
    place(pin, pinned);
  }
  const mark = pinned || hovered;
  $("km-joint").textContent = mark
    ? `${jointName(mark)}: joint ${mark.joint}, parent ${clips[mark.clip].parents[mark.joint]}`
    : "";
}

const canvas = renderer.domElement;
let pressedAt = null;
canvas.addEventListener("pointermove", (e) => {
  const found = jointAt(e.clientX, e.clientY);
  const same = found && hovered && found.clip === hovered.clip && found.joint === hovered.joint;
  if (!same && (found || hovered)) {
    hovered = found;
    dirty = true;
  }
});
canvas.addEventListener("pointerleave", () => {
  if (hovered) {
    hovered = null;
    dirty = true;
  }
});
canvas.addEventListener("pointerdown", (e) => {
  pressedAt = [e.clientX, e.clientY];
});
canvas.addEventListener("pointerup", (e) => {
  if (pressedAt && Math.hypot(e.clientX - pressedAt[0], e.clientY - pressedAt[1]) < 4) {
    pinned = jointAt(e.clientX, e.clientY);
    dirty = true;
  }
  pressedAt = null;
});

// ------------------------------------------------------------------ legend, size, loop

$("km-legend").replaceChildren(
  ...clips.map((c) => {
    const row = document.createElement("div");
    const swatch = document.createElement("span");
    swatch.className = "km-swatch";
    swatch.style.background = c.color;
    const fps = c.frameTime > 0 ? `${+(1 / c.dt).toPrecision(4)} fps` : "one pose";
    row.append(swatch, `${c.label}: ${c.joints} joints, ${c.frames} frames at ${fps}`);
    return row;
  }),
);

function resize() {
  const w = Math.max(view.clientWidth, 1);
  const h = Math.max(view.clientHeight, 1);
  renderer.setSize(w, h);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  dirty = true;
}
new ResizeObserver(resize).observe(view);
resize();

let last = null;
function tick(now) {
  if (playing && last !== null) {
    time += (speed * (now - last)) / 1000;
    if (time > duration) {
      if (loop.checked && duration > 0) {
        time %= duration + 1 / rate;
      } else {
        time = duration;
        setPlaying(false);
      }
    }
    showTime();
    dirty = true;
  }
  last = now;
  if (dirty) draw();
  requestAnimationFrame(tick);
}

setFrame(0);
window.kinemathViewer = {
  ready: true,
  scriptStartMs,
  firstFrameMs: performance.now(),
  frameCount,
  clips: clips.map((c) => ({ label: c.label, names: c.names.slice(), frames: c.frames })),
  frame: currentFrame,
  clipFrame: (n) => clipFrame(n),
  setFrame,
  play: () => setPlaying(true),
  pause: () => setPlaying(false),
  playing: () => playing,
  projectJoint: (n, j) => {
    const p = project(n, j);
    return { x: p.x, y: p.y };
  },
  hovered: () => (hovered ? jointName(hovered) : null),
};
requestAnimationFrame(tick);
