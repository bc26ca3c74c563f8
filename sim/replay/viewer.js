// The 3-D replay viewer (sim/include/fsrl/sim/replay.h): bundled with three.js by esbuild at build
// time, compressed into the library and inlined into every page. Reads the page's JSON
// (#fsrl-data), decodes an episode's frames exactly as replay.cc encoded them, and draws the
// field, the goal, the robot's bodies, the ball, footprints and the ball's path. z is up, as in
// the simulator; lengths in metres.
import * as THREE from 'three';
import {OrbitControls} from 'three-orbit-controls';  // three's examples/jsm/controls/OrbitControls.js

const BODIES = ['torso', 'left_foot', 'right_foot', 'left_thigh', 'left_tibia', 'right_thigh', 'right_tibia'];
const CHANNELS = 4 + 7 * BODIES.length;  // time, ball xyz; per body origin xyz, quaternion xyzw
const COLOURS = {
  carpet: 0x2e7d32, line: 0xffffff, goal: 0xf5f5f5, ball: 0xff7f0e, torso: 0x9e9e9e, leg: 0x616161,
  left_foot: 0x1f77b4, right_foot: 0xd62728, path: 0xffe082, touch: 0xe91e63,
};
const data = JSON.parse(document.getElementById('fsrl-data').textContent);
const $ = (id) => document.getElementById(id);

async function inflate(b64, format) {
  const text = atob(b64);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream(format));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}

// Undoes replay.cc's encode_frames: byte planes, then the XOR with the channel's previous value.
function decodeFrames(planes, n) {
  if (planes.length !== 4 * CHANNELS * n) throw new Error(`frames: ${planes.length} bytes for ${n} frames`);
  const bits = new Uint32Array(CHANNELS * n);
  for (let c = 0; c < CHANNELS; ++c) {
    let previous = 0;
    const base = c * 4 * n;
    for (let i = 0; i < n; ++i) {
      const x = (planes[base + i] | planes[base + n + i] << 8 | planes[base + 2 * n + i] << 16 |
                 planes[base + 3 * n + i] << 24) >>> 0;
      previous = (x ^ previous) >>> 0;
      bits[c * n + i] = previous;
    }
  }
  return new Float32Array(bits.buffer);
}

class Episode {
  constructor(meta, values) {
    this.meta = meta;
    this.n = meta.frames;
    this.values = values;
    this.duration = this.time(this.n - 1) - this.time(0);
  }
  channel(c, i) { return this.values[c * this.n + i]; }
  time(i) { return this.channel(0, i); }
  ball(i) { return [1, 2, 3].map((c) => this.channel(c, i)); }
  origin(body, i) { const c = 4 + 7 * body; return [c, c + 1, c + 2].map((k) => this.channel(k, i)); }
  quaternion(body, i) { const c = 4 + 7 * body + 3; return [c, c + 1, c + 2, c + 3].map((k) => this.channel(k, i)); }
  // The last frame at or before time t (binary search).
  frameAt(t) {
    let lo = 0, hi = this.n - 1;
    if (t <= this.time(0)) return 0;
    if (t >= this.time(hi)) return hi;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (this.time(mid) <= t) lo = mid; else hi = mid;
    }
    return lo;
  }
  // The decision in force at t, or null before the first.
  decisionAt(t) {
    let d = null;
    for (const x of this.meta.decisions) if (x[0] <= t + 1e-9) d = x;
    return d;
  }
  // Where a foot stood still on the carpet: one mark per landing.
  footprints(body) {
    const marks = [];
    for (let i = 1; i < this.n; ++i) {
      const a = this.origin(body, i - 1), b = this.origin(body, i);
      const still = Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]) < 1e-6;
      const down = b[2] < data.bodies.foot[2] / 2 + 0.002;
      const last = marks[marks.length - 1];
      if (still && down && (!last || Math.hypot(last.p[0] - b[0], last.p[1] - b[1]) > 0.01)) {
        marks.push({p: b, q: this.quaternion(body, i)});
      }
    }
    return marks;
  }
}

// --- the scene ---
const container = $('viewer');
const renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
renderer.setPixelRatio(window.devicePixelRatio || 1);
container.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xdfe6ee);
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, renderer.domElement);
scene.add(new THREE.HemisphereLight(0xffffff, 0x445544, 0.75));
const sun = new THREE.DirectionalLight(0xffffff, 0.55);
sun.position.set(2, -3, 6);
scene.add(sun);

function box(size, colour, opacity = 1) {
  const material = new THREE.MeshLambertMaterial({color: colour, transparent: opacity < 1, opacity});
  return new THREE.Mesh(new THREE.BoxBufferGeometry(size[0], size[1], size[2]), material);
}
function line(points, colour, closed = false) {
  const g = new THREE.BufferGeometry().setFromPoints(points.map((p) => new THREE.Vector3(p[0], p[1], p[2] || 0.003)));
  return new (closed ? THREE.LineLoop : THREE.Line)(g, new THREE.LineBasicMaterial({color: colour}));
}

function buildField() {
  const f = data.field;
  const carpet = new THREE.Mesh(new THREE.PlaneBufferGeometry(f.carpet_length, f.carpet_width),
                                new THREE.MeshLambertMaterial({color: COLOURS.carpet}));
  carpet.position.set(f.length / 2, 0, 0);
  scene.add(carpet);
  const hl = f.length, hw = f.width / 2;
  scene.add(line([[0, -hw], [hl, -hw], [hl, hw], [0, hw]], COLOURS.line, true));
  scene.add(line([[hl / 2, -hw], [hl / 2, hw]], COLOURS.line));
  const circle = [];
  for (let k = 0; k < 64; ++k) circle.push([hl / 2 + 0.75 * Math.cos(k / 32 * Math.PI), 0.75 * Math.sin(k / 32 * Math.PI)]);
  scene.add(line(circle, COLOURS.line, true));
  // The goal at x = 0 (the target's goal line), opening towards +x: posts, crossbar, net frame.
  const g = f.goal_width / 2, height = 0.8, depth = 0.5, r = 0.05;
  for (const y of [-g, g]) {
    const post = new THREE.Mesh(new THREE.CylinderBufferGeometry(r, r, height, 16),
                                new THREE.MeshLambertMaterial({color: COLOURS.goal}));
    post.rotation.x = Math.PI / 2;
    post.position.set(-r, y, height / 2);
    scene.add(post);
  }
  const bar = box([2 * r, 2 * g + 2 * r, 2 * r], COLOURS.goal);
  bar.position.set(-r, 0, height);
  scene.add(bar);
  scene.add(line([[0, -g, height], [-depth, -g, height], [-depth, -g, 0]], 0xbbbbbb));
  scene.add(line([[0, g, height], [-depth, g, height], [-depth, g, 0]], 0xbbbbbb));
  scene.add(line([[-depth, -g, height], [-depth, g, height]], 0xbbbbbb));
}

const robot = {};
function buildRobot() {
  const b = data.bodies;
  const add = (name, size, colour, offsetZ) => {
    const group = new THREE.Group();
    const mesh = box(size, colour);
    mesh.position.z = offsetZ;
    group.add(mesh);
    scene.add(group);
    robot[name] = group;
  };
  add('torso', b.torso, COLOURS.torso, 0);
  add('left_foot', b.foot, COLOURS.left_foot, 0);
  add('right_foot', b.foot, COLOURS.right_foot, 0);
  for (const side of ['left', 'right']) {
    add(side + '_thigh', b.thigh, COLOURS.leg, -b.thigh[2] / 2);
    add(side + '_tibia', b.tibia, COLOURS.leg, -b.tibia[2] / 2);
  }
}
const ball = new THREE.Mesh(new THREE.SphereBufferGeometry(data.ball_radius, 32, 16),
                            new THREE.MeshLambertMaterial({color: COLOURS.ball}));
scene.add(ball);
buildField();
buildRobot();

// --- the episode shown ---
let episode = null, t0 = 0, t = 0, playing = false, speed = 1;
const episodeObjects = new THREE.Group();
scene.add(episodeObjects);
const decoded = new Map();

async function load(k) {
  if (!decoded.has(k)) {
    const meta = data.episodes[k];
    decoded.set(k, new Episode(meta, decodeFrames(await inflate(meta.data, 'deflate'), meta.frames)));
  }
  episode = decoded.get(k);
  t0 = episode.time(0);
  t = t0;
  while (episodeObjects.children.length) episodeObjects.remove(episodeObjects.children[0]);
  const path = [];
  for (let i = 0; i < episode.n; ++i) {
    const p = episode.ball(i);
    path.push([p[0], p[1], 0.004]);
  }
  episodeObjects.add(line(path, COLOURS.path));
  for (const [body, colour] of [[1, COLOURS.left_foot], [2, COLOURS.right_foot]]) {
    const [fx, fy] = [data.bodies.foot[0] / 2, data.bodies.foot[1] / 2];
    for (const m of episode.footprints(body)) {
      const mark = line([[-fx, -fy, 0], [fx, -fy, 0], [fx, fy, 0], [-fx, fy, 0]], colour, true);
      mark.position.set(m.p[0], m.p[1], 0);
      mark.quaternion.set(m.q[0], m.q[1], m.q[2], m.q[3]);
      episodeObjects.add(mark);
    }
  }
  for (const touch of episode.meta.touches) {
    const cross = line([[touch.ball[0] - 0.04, touch.ball[1] - 0.04, 0.005], [touch.ball[0] + 0.04, touch.ball[1] + 0.04, 0.005]], COLOURS.touch);
    const cross2 = line([[touch.ball[0] - 0.04, touch.ball[1] + 0.04, 0.005], [touch.ball[0] + 0.04, touch.ball[1] - 0.04, 0.005]], COLOURS.touch);
    episodeObjects.add(cross, cross2);
  }
  $('scrub').max = episode.duration.toFixed(3);
  $('outcome').textContent = episode.meta.outcome || '';
  $('touches').innerHTML = '';
  for (const touch of episode.meta.touches) {
    const li = document.createElement('li');
    li.textContent = `${(touch.time - t0).toFixed(3)} s: ${touch.foot} foot, ball at (${touch.ball[0].toFixed(3)}, ${touch.ball[1].toFixed(3)})`;
    li.dataset.time = touch.time;
    $('touches').appendChild(li);
  }
  if (!episode.meta.touches.length) $('touches').innerHTML = '<li>none</li>';
  preset(currentPreset);
  show();
}

// Poses the bodies at time t: exact at a frame's time, linear (slerp for rotations) between frames.
function pose() {
  const i = episode.frameAt(t), j = Math.min(i + 1, episode.n - 1);
  const span = episode.time(j) - episode.time(i);
  const w = span > 0 ? Math.min(1, Math.max(0, (t - episode.time(i)) / span)) : 0;
  const lerp = (a, b) => a.map((x, k) => w === 0 ? x : x + (b[k] - x) * w);
  BODIES.forEach((name, body) => {
    const p = lerp(episode.origin(body, i), episode.origin(body, j));
    robot[name].position.set(p[0], p[1], p[2]);
    const qa = new THREE.Quaternion(...episode.quaternion(body, i));
    if (w > 0) qa.slerp(new THREE.Quaternion(...episode.quaternion(body, j)), w);
    robot[name].quaternion.copy(qa);
  });
  const b = lerp(episode.ball(i), episode.ball(j));
  ball.position.set(b[0], b[1], b[2]);
  return i;
}

const SPEEDS = [0.1, 0.25, 0.5, 1, 2, 4];
let currentPreset = 'behind';
// Camera presets around the robot and the ball at the current time.
function preset(name) {
  currentPreset = name;
  const i = episode ? episode.frameAt(t) : 0;
  const torso = episode ? episode.origin(0, i) : [1, 0, 0.3];
  const q = episode ? episode.quaternion(0, i) : [0, 0, 0, 1];
  const heading = Math.atan2(2 * (q[3] * q[2] + q[0] * q[1]), 1 - 2 * (q[1] * q[1] + q[2] * q[2]));
  const b = episode ? episode.ball(i) : [1, 0, 0];
  // Looking at the point between the robot and the ball, at most 0.6 m ahead of the robot.
  const ahead = Math.min(0.6, Math.hypot(b[0] - torso[0], b[1] - torso[1]) / 2);
  const c = Math.cos(heading), s = Math.sin(heading);
  const target = new THREE.Vector3(torso[0] + ahead * c, torso[1] + ahead * s, 0.08);
  if (name === 'above') camera.position.set(target.x - 0.01 * c, target.y - 0.01 * s, 2.4);
  if (name === 'behind') camera.position.set(torso[0] - 1.1 * c, torso[1] - 1.1 * s, 0.6);
  if (name === 'side') camera.position.set(target.x + 1.3 * s, target.y - 1.3 * c, 0.3);
  controls.target.copy(target);
  controls.update();
  document.querySelectorAll('[data-camera]').forEach((el) => el.classList.toggle('on', el.dataset.camera === name));
}

function show() {
  const i = pose();
  const d = episode.decisionAt(t);
  $('time').textContent = `${(t - t0).toFixed(3)} s of ${episode.duration.toFixed(3)} s (frame ${i + 1} of ${episode.n})`;
  $('phase').textContent = d ? String(d[1]) : '-';
  $('command').textContent = d
    ? `vx ${(d[2] * 1000).toFixed(0)} mm/s, vy ${(d[3] * 1000).toFixed(0)} mm/s, vtheta ${(d[4] * 180 / Math.PI).toFixed(1)} deg/s`
    : '-';
  document.querySelectorAll('#touches li[data-time]').forEach((li) => li.classList.toggle('passed', Number(li.dataset.time) <= t + 1e-9));
  $('scrub').value = (t - t0).toFixed(3);
  renderer.render(scene, camera);
}

function resize() {
  const w = container.clientWidth, h = container.clientHeight;
  renderer.setSize(w, h);
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
  if (episode) show();
}

let last = null;
function tick(now) {
  if (playing && episode && last !== null) {
    t += (now - last) / 1000 * speed;
    if (t >= t0 + episode.duration) {
      t = t0 + episode.duration;
      playing = false;
      $('play').textContent = 'play';
    }
    show();
  }
  last = now;
  requestAnimationFrame(tick);
}

// --- controls ---
function setPlaying(on) {
  if (on && t >= t0 + episode.duration) t = t0;
  playing = on;
  $('play').textContent = on ? 'pause' : 'play';
}
$('play').addEventListener('click', () => setPlaying(!playing));
$('scrub').addEventListener('input', (e) => { t = t0 + Number(e.target.value); setPlaying(false); show(); });
for (const s of SPEEDS) {
  const o = document.createElement('option');
  o.value = s;
  o.textContent = `${s}x`;
  if (s === 1) o.selected = true;
  $('speed').appendChild(o);
}
$('speed').addEventListener('change', (e) => { speed = Number(e.target.value); });
document.querySelectorAll('[data-camera]').forEach((el) => el.addEventListener('click', () => { preset(el.dataset.camera); show(); }));
controls.addEventListener('change', () => { if (episode && !playing) renderer.render(scene, camera); });
data.episodes.forEach((e, k) => {
  const o = document.createElement('option');
  o.value = k;
  o.textContent = e.title + (e.outcome ? ': ' + e.outcome : '');
  $('episode').appendChild(o);
});
$('episode').addEventListener('change', (e) => { setPlaying(false); load(Number(e.target.value)); });
if (data.episodes.length < 2) $('episode').style.display = 'none';
window.addEventListener('resize', resize);
document.addEventListener('keydown', (e) => {
  if (e.target.tagName === 'SELECT' || e.target.tagName === 'INPUT') return;
  if (e.key === ' ') { setPlaying(!playing); e.preventDefault(); }
});

// --- the hook for tests and scripts ---
const ready = load(0).then(() => { resize(); requestAnimationFrame(tick); });
window.fsrlReplay = {
  ready,
  episodes: () => data.episodes.length,
  select: (k) => { setPlaying(false); return load(k); },
  frameCount: () => episode.n,
  // The recorded values of frame i, as the page holds them (float32).
  frame: (i) => ({
    time: episode.time(i), ball: episode.ball(i), left_foot: episode.origin(1, i), right_foot: episode.origin(2, i),
    torso: episode.origin(0, i),
  }),
  touches: () => episode.meta.touches,
  seekFrame: (i) => { setPlaying(false); t = episode.time(i); show(); return i; },
  seekTime: (seconds) => { setPlaying(false); t = t0 + seconds; show(); return episode.frameAt(t); },
  camera: (name) => { preset(name); show(); },
  // Where the ball's and the feet's centres are drawn now, in CSS pixels from the canvas's corner.
  screen: () => {
    const at = (o) => {
      const v = o.getWorldPosition(new THREE.Vector3()).project(camera);
      const r = renderer.domElement.getBoundingClientRect();
      return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height];
    };
    return {ball: at(ball), left_foot: at(robot.left_foot), right_foot: at(robot.right_foot)};
  },
};
