// The 3-D view of a kanegen run: reads the scene embedded in the page (#kanegen-scene),
// draws it with three.js and plays the trajectory. Every pose comes computed in the
// scene; this script only places things. In the address, `#t=1.5` shows that time,
// paused; `&speed=2` sets the speed; `&size=800x600` fixes the size of the 3-D view.
import * as THREE from 'three';

const errors = [];
function fail(message) {
  errors.push(String(message));
  document.body.dataset.errors = JSON.stringify(errors);
  const box = document.getElementById('errors');
  if (box) { box.textContent = errors.join('\n'); box.style.display = 'block'; }
}
window.addEventListener('error', (e) => fail(e.message));
window.addEventListener('unhandledrejection', (e) => fail(e.reason));

const S = JSON.parse(document.getElementById('kanegen-scene').textContent);
const view = document.getElementById('view');
const panel = document.getElementById('panel');
const V = (a) => new THREE.Vector3(a[0], a[1], a[2]);
const R = S.radius;
const hash = new URLSearchParams(location.hash.slice(1));
if (hash.has('size')) {
  const [w, h] = hash.get('size').split('x').map(Number);
  Object.assign(view.style, { flex: 'none', width: `${w}px`, height: `${h}px` });
}

// Layout of one frame's numbers.
const nb = S.bodies.length;
const offBeams = nb * 7;
const beamOff = [];
let off = offBeams;
for (const b of S.beams) { beamOff.push(off); off += 3 * b.samples; }
const offAbs = off;
off += 6 * S.absorbers.length;
const offPts = off;
off += 3 * S.points.length;
// Loads: where each acts and its force as a fraction of the largest of the run.
const offLoads = off;
off += 6 * S.loads.count;
const offOut = off;

// Renderer, scene, lights.
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
view.appendChild(renderer.domElement);
const errBox = document.createElement('div');
errBox.id = 'errors';
view.appendChild(errBox);
if (errors.length) { errBox.textContent = errors.join('\n'); errBox.style.display = 'block'; }
const labels = document.createElement('div');
labels.id = 'labels';
view.appendChild(labels);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1b1e23);
scene.add(new THREE.HemisphereLight(0xffffff, 0x404850, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.8);
sun.position.copy(V(S.up).multiplyScalar(3 * R).add(new THREE.Vector3(R, 0.5 * R, 2 * R)));
scene.add(sun);
const camera = new THREE.PerspectiveCamera(S.camera.fov, 1, R * 1e-3, R * 100);
camera.up.copy(V(S.camera.up));

// A grid: in the plane of a planar scene behind it, else at the scene's lowest point.
{
  const nice = (x) => { const p = Math.pow(10, Math.floor(Math.log10(x))); const m = x / p; return (m <= 1 ? 1 : m <= 2 ? 2 : m <= 5 ? 5 : 10) * p; };
  const size = nice(4 * R);
  const grid = new THREE.GridHelper(size, 20, 0x3a424e, 0x2c323b);
  const target = V(S.camera.target);
  const look = V(S.camera.position).sub(target).normalize();
  const planar = Math.max(Math.abs(look.x), Math.abs(look.y), Math.abs(look.z)) > 0.999;
  const normal = planar ? look : V(S.up);
  grid.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), normal);
  const along = planar ? -0.05 * R : S.floor - normal.dot(target);
  grid.position.copy(target).add(normal.clone().multiplyScalar(along));
  scene.add(grid);
}

const lit = (colour) => new THREE.MeshStandardMaterial({ color: colour, roughness: 0.6, metalness: 0.1 });
const drawn = { bodies: 0, joints: 0, beams: 0, absorbers: 0, points: 0, arrows: 0 };

// Rigid bodies: a group per body frame, the shape inside it.
const groups = S.bodies.map((b) => {
  const g = new THREE.Group();
  let mesh = null;
  if (b.shape === 'box') {
    mesh = new THREE.Mesh(new THREE.BoxGeometry(b.size[0], b.size[1], b.size[2]), lit(b.colour));
  } else if (b.shape === 'sphere') {
    mesh = new THREE.Mesh(new THREE.SphereGeometry(b.size[0], 24, 16), lit(b.colour));
  } else if (b.shape === 'cylinder') {
    mesh = new THREE.Mesh(new THREE.CylinderGeometry(b.size[0], b.size[0], b.size[1], 24), lit(b.colour));
  }
  if (mesh) {
    mesh.position.copy(V(b.at));
    mesh.quaternion.set(b.rotation[0], b.rotation[1], b.rotation[2], b.rotation[3]);
    g.add(mesh);
    drawn.bodies += 1;
  }
  scene.add(g);
  return g;
});
// Joints: light markers at their child frames, seen through the bodies.
const jointGeometry = new THREE.SphereGeometry(0.016 * R, 16, 12);
const jointMaterial = new THREE.MeshBasicMaterial({ color: 0xd8dde4, depthTest: false, transparent: true, opacity: 0.85 });
for (const j of S.joints) {
  const m = new THREE.Mesh(jointGeometry, jointMaterial);
  m.renderOrder = 5;
  groups[j.body].add(m);
  drawn.joints += 1;
}

// Beams: segments between the sampled material points, and a ball at each sample.
const unitY = new THREE.Vector3(0, 1, 0);
const beams = S.beams.map((b) => {
  const material = lit(b.colour);
  const segment = new THREE.CylinderGeometry(b.radius, b.radius, 1, 12);
  const ball = new THREE.SphereGeometry(b.radius, 12, 8);
  const segs = [], balls = [];
  for (let i = 0; i < b.samples; i++) {
    if (i + 1 < b.samples) { const m = new THREE.Mesh(segment, material); segs.push(m); scene.add(m); }
    const k = new THREE.Mesh(ball, material); balls.push(k); scene.add(k);
    if (b.hidden) { k.visible = false; if (segs.length) segs[segs.length - 1].visible = false; }
  }
  if (!b.hidden) drawn.beams += 1;
  return { segs, balls };
});
function place(mesh, a, b) {
  const d = b.clone().sub(a);
  const l = d.length();
  mesh.position.copy(a).add(b).multiplyScalar(0.5);
  mesh.scale.set(1, Math.max(l, 1e-12), 1);
  if (l > 0) mesh.quaternion.setFromUnitVectors(unitY, d.divideScalar(l));
}

// Absorbers: the slider from the attachment point, and the particle.
const absorbers = S.absorbers.map((a) => {
  const rail = new THREE.Mesh(new THREE.CylinderGeometry(0.15 * a.size, 0.15 * a.size, 1, 8), lit(0x9aa4b0));
  const mass = new THREE.Mesh(new THREE.BoxGeometry(a.size, a.size, a.size), lit(0x3fb27f));
  scene.add(rail, mass);
  drawn.absorbers += 1;
  return { rail, mass };
});

// Named points: unlit dots drawn over everything, with their names.
const points = S.points.map((p) => {
  const m = new THREE.Mesh(new THREE.SphereGeometry(0.02 * R, 16, 12),
    new THREE.MeshBasicMaterial({ color: p.colour, depthTest: false }));
  m.renderOrder = 10;
  scene.add(m);
  const label = document.createElement('div');
  label.textContent = p.name;
  labels.appendChild(label);
  drawn.points += 1;
  return { mesh: m, label };
});

// Arrows of impulses and loads, shown while they act, over everything.
function arrow(colour) {
  const h = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.25 * R, colour, 0.07 * R, 0.04 * R);
  for (const part of [h.line, h.cone]) { part.material.depthTest = false; part.renderOrder = 8; }
  h.visible = false;
  scene.add(h);
  drawn.arrows += 1;
  return h;
}
const arrows = S.arrows.map(() => arrow(0xff6a2a));

const loadArrows = [];
for (let i = 0; i < S.loads.count; i++) loadArrows.push(arrow(0xffc02a));

// The panel: title, controls, time, outputs, plot.
const fmt = (x) => (Math.abs(x) >= 1e4 || (Math.abs(x) < 1e-3 && x !== 0)) ? x.toExponential(4) : x.toFixed(5);
panel.innerHTML = `
  <h1></h1><div class="model"></div>
  <div class="time" id="time"></div>
  <div class="row"><button id="play">Play</button>
    <label>speed <select id="speed"></select></label></div>
  <input type="range" id="scrub" min="0" step="1">
  <table id="outputs"></table>
  <canvas class="plot" id="plot" width="272" height="150"></canvas>
  <div class="note" id="exaggeration"></div>
  <div class="note" id="legend"></div>
  <div class="note">Drag to orbit, right-drag or shift-drag to pan, wheel to zoom, double-click to reset. Space plays and pauses; the arrow keys step one sample.</div>`;
panel.querySelector('h1').textContent = S.scenario;
panel.querySelector('.model').textContent = `model ${S.model}, ${S.t.length} samples over ${S.duration} s`;
const ex = S.exaggeration;
const notes = [];
if (S.beams.length) notes.push(`beam deflections ×${ex.beams}`);
if (S.absorbers.length) notes.push(`absorber strokes ×${ex.absorbers}`);
document.getElementById('exaggeration').textContent = notes.length ? `Drawn with ${notes.join(', ')}.` : '';
document.getElementById('legend').innerHTML = S.points.map((p) =>
  `<span class="swatch" style="background:${p.colour}"></span>${p.name}`).join(' &nbsp; ');
const speeds = [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50];
const speedBox = document.getElementById('speed');
for (const s of speeds) { const o = document.createElement('option'); o.value = s; o.textContent = `${s}×`; speedBox.appendChild(o); }
let speed = Number(hash.get('speed')) || speeds.find((s) => S.duration / s <= 30) || 50;
speedBox.value = speed;
speedBox.onchange = () => { speed = Number(speedBox.value); };
const scrub = document.getElementById('scrub');
scrub.max = S.t.length - 1;
const outRows = S.outputs.map((o, i) => {
  const tr = document.createElement('tr');
  tr.innerHTML = `<td><span class="swatch" style="background:${plotColour(i)}"></span></td><td class="v"></td>`;
  tr.children[0].append(`${o.name}${o.unit ? ` (${o.unit})` : ''}`);
  document.getElementById('outputs').appendChild(tr);
  return tr.children[1];
});
function plotColour(i) { return ['#6cb4ff', '#ffb454', '#7ddc7d', '#e08cff', '#ff7b7b', '#c0c8d0'][i % 6]; }

// The plot of the outputs over the run (each scaled to its own range), with a cursor.
const plot = document.getElementById('plot');
const pctx = plot.getContext('2d');
const plotBase = document.createElement('canvas');
plotBase.width = plot.width; plotBase.height = plot.height;
{
  const c = plotBase.getContext('2d');
  const W = plot.width, H = plot.height, t0 = S.t[0], t1 = S.t[S.t.length - 1] || 1;
  S.outputs.forEach((o, i) => {
    let lo = Infinity, hi = -Infinity;
    for (const f of S.frames) { const v = f[offOut + i]; if (isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }
    if (!(hi > lo)) { hi = lo + 1; lo -= 1; }
    c.strokeStyle = plotColour(i); c.lineWidth = 1; c.beginPath();
    S.frames.forEach((f, k) => {
      const x = (S.t[k] - t0) / (t1 - t0 || 1) * (W - 8) + 4;
      const y = H - 6 - (f[offOut + i] - lo) / (hi - lo) * (H - 12);
      if (k === 0) c.moveTo(x, y); else c.lineTo(x, y);
    });
    c.stroke();
  });
}

// The camera: orbit about the target, pan, zoom.
const home = { position: V(S.camera.position), target: V(S.camera.target) };
const target = home.target.clone();
function fit() {
  const w = Math.max(view.clientWidth, 1), h = Math.max(view.clientHeight, 1);
  renderer.setSize(w, h, false);
  renderer.domElement.style.width = w + 'px';
  renderer.domElement.style.height = h + 'px';
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}
function reset() {
  target.copy(home.target);
  const d = home.position.clone().sub(home.target);
  // A narrow view needs more distance for the same width.
  if (camera.aspect < 1) d.multiplyScalar(1 / camera.aspect);
  camera.position.copy(target).add(d);
  camera.lookAt(target);
}
fit();
reset();
let drag = null;
renderer.domElement.addEventListener('contextmenu', (e) => e.preventDefault());
renderer.domElement.addEventListener('pointerdown', (e) => {
  drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey };
  renderer.domElement.setPointerCapture(e.pointerId);
});
renderer.domElement.addEventListener('pointerup', () => { drag = null; });
renderer.domElement.addEventListener('pointermove', (e) => {
  if (!drag) return;
  const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  drag.x = e.clientX; drag.y = e.clientY;
  const offset = camera.position.clone().sub(target);
  if (drag.pan) {
    const k = offset.length() * 2 * Math.tan(camera.fov * Math.PI / 360) / view.clientHeight;
    const right = new THREE.Vector3().setFromMatrixColumn(camera.matrix, 0);
    const up = new THREE.Vector3().setFromMatrixColumn(camera.matrix, 1);
    const move = right.multiplyScalar(-dx * k).add(up.multiplyScalar(dy * k));
    target.add(move); camera.position.add(move);
  } else {
    const up = camera.up.clone().normalize();
    offset.applyAxisAngle(up, -dx * 0.008);
    const right = offset.clone().cross(up).normalize();
    const turned = offset.clone().applyAxisAngle(right, dy * 0.008);
    if (Math.abs(turned.clone().normalize().dot(up)) < 0.995) offset.copy(turned);
    camera.position.copy(target).add(offset);
  }
  camera.lookAt(target);
  draw();
});
renderer.domElement.addEventListener('wheel', (e) => {
  e.preventDefault();
  const offset = camera.position.clone().sub(target).multiplyScalar(Math.exp(e.deltaY * 0.001));
  camera.position.copy(target).add(offset);
  draw();
}, { passive: false });
renderer.domElement.addEventListener('dblclick', () => { reset(); draw(); });
window.addEventListener('resize', () => { fit(); draw(); });

// Playing.
let frame = 0, playing = false, clock = 0, last = null;
function frameAt(t) {
  let lo = 0, hi = S.t.length - 1;
  while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (S.t[mid] <= t + 1e-9) lo = mid; else hi = mid - 1; }
  return lo;
}
function show(k) {
  frame = k;
  const f = S.frames[k];
  S.bodies.forEach((b, i) => {
    const o = 7 * i;
    groups[i].position.set(f[o], f[o + 1], f[o + 2]);
    groups[i].quaternion.set(f[o + 3], f[o + 4], f[o + 5], f[o + 6]);
  });
  S.beams.forEach((b, i) => {
    const o = beamOff[i];
    const p = (s) => new THREE.Vector3(f[o + 3 * s], f[o + 3 * s + 1], f[o + 3 * s + 2]);
    for (let s = 0; s < b.samples; s++) {
      beams[i].balls[s].position.copy(p(s));
      if (s + 1 < b.samples) place(beams[i].segs[s], p(s), p(s + 1));
    }
  });
  S.absorbers.forEach((a, i) => {
    const o = offAbs + 6 * i;
    const r = new THREE.Vector3(f[o], f[o + 1], f[o + 2]), p = new THREE.Vector3(f[o + 3], f[o + 4], f[o + 5]);
    place(absorbers[i].rail, r, p);
    absorbers[i].mass.position.copy(p);
    absorbers[i].mass.quaternion.copy(absorbers[i].rail.quaternion);
  });
  S.points.forEach((p, i) => {
    const o = offPts + 3 * i;
    points[i].mesh.position.set(f[o], f[o + 1], f[o + 2]);
  });
  const t = S.t[k];
  S.arrows.forEach((a, i) => {
    const on = t >= a.from - 1e-12 && t <= a.to;
    arrows[i].visible = on;
    if (on) {
      const d = V(a.direction).normalize();
      const tip = points[a.point].mesh.position;
      arrows[i].setDirection(d);
      arrows[i].position.copy(tip).sub(d.clone().multiplyScalar(0.25 * R));
    }
  });
  loadArrows.forEach((h, i) => {
    const o = offLoads + 6 * i;
    const p = new THREE.Vector3(f[o], f[o + 1], f[o + 2]), d = new THREE.Vector3(f[o + 3], f[o + 4], f[o + 5]);
    const l = d.length();
    h.visible = l > 0;
    if (l > 0) {
      const len = 0.3 * R * Math.max(l, 0.15);
      d.divideScalar(l);
      h.setDirection(d);
      h.setLength(len, Math.min(0.07 * R, 0.4 * len), Math.min(0.04 * R, 0.25 * len));
      h.position.copy(p).sub(d.clone().multiplyScalar(len));
    }
  });
  document.getElementById('time').textContent = `t = ${t.toFixed(3)} s`;
  scrub.value = k;
  S.outputs.forEach((o, i) => { outRows[i].textContent = fmt(f[offOut + i]); });
  pctx.clearRect(0, 0, plot.width, plot.height);
  pctx.drawImage(plotBase, 0, 0);
  const t0 = S.t[0], t1 = S.t[S.t.length - 1] || 1;
  const x = (t - t0) / (t1 - t0 || 1) * (plot.width - 8) + 4;
  pctx.strokeStyle = '#ffffff'; pctx.beginPath(); pctx.moveTo(x, 0); pctx.lineTo(x, plot.height); pctx.stroke();
  document.body.dataset.frame = k;
  document.body.dataset.time = t;
  draw();
}
function draw() {
  renderer.render(scene, camera);
  const w = view.clientWidth, h = view.clientHeight;
  points.forEach((p) => {
    const v = p.mesh.position.clone().project(camera);
    p.label.style.left = `${(v.x + 1) / 2 * w}px`;
    p.label.style.top = `${(1 - v.y) / 2 * h}px`;
  });
  const rect = renderer.domElement.getBoundingClientRect();
  document.body.dataset.canvas = JSON.stringify([rect.left, rect.top, rect.width, rect.height]);
  document.body.dataset.camera = JSON.stringify({
    position: camera.position.toArray(), target: target.toArray(), up: camera.up.toArray(),
    fov: camera.fov, aspect: camera.aspect,
  });
}
function tick(now) {
  if (!playing) return;
  if (last !== null) clock += (now - last) / 1000 * speed;
  last = now;
  const k = frameAt(S.t[0] + clock);
  if (k !== frame) show(k);
  if (k >= S.t.length - 1) { setPlaying(false); return; }
  requestAnimationFrame(tick);
}
function setPlaying(on) {
  playing = on;
  document.getElementById('play').textContent = on ? 'Pause' : 'Play';
  if (on) {
    if (frame >= S.t.length - 1) show(0);
    clock = S.t[frame] - S.t[0]; last = null;
    requestAnimationFrame(tick);
  }
}
document.getElementById('play').onclick = () => setPlaying(!playing);
scrub.oninput = () => { show(Number(scrub.value)); clock = S.t[frame] - S.t[0]; last = null; };
window.addEventListener('keydown', (e) => {
  if (e.target instanceof HTMLSelectElement) return;
  if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
  // The arrows step one shown sample, paused.
  const step = { ArrowRight: 1, ArrowLeft: -1 }[e.key];
  if (step) {
    e.preventDefault();
    setPlaying(false);
    show(Math.min(Math.max(frame + step, 0), S.t.length - 1));
    clock = S.t[frame] - S.t[0]; last = null;
  }
});

const start = hash.has('t') ? frameAt(Number(hash.get('t'))) : 0;
show(start);
document.body.dataset.drawn = JSON.stringify(drawn);
if (!hash.has('t') && !hash.has('paused')) setPlaying(true);
