// The browser hand: the paper's abstract hand (joints as spheres, bones as cylinders) and the
// raw markers, coloured by the tracker's confidence, fed live over a WebSocket by
// `fingertrack serve`; a scrubber moves back through the last minute or through a solved take.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { buildSkinnedHand } from './skinhand.js';

const state = {
  hello: null, hands: [], frames: 0, lastFrame: null, status: null,
  history: [], historyMax: 3600, // 60 s at the server's 60 Hz push rate
  solved: null, playing: true, source: 'live', cursor: 0,
  view: 'mesh', // 'mesh' (the skinned hand), 'skeleton' (spheres and cylinders) or 'both'
};
window.__ft = state; // for tests and the console

// ---- scene ---------------------------------------------------------------------------------
const view = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x15171c);
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 50);
camera.position.set(0.35, 1.45, 0.55);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0, 1.1, 0);
scene.add(new THREE.HemisphereLight(0xffffff, 0x303040, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.4);
sun.position.set(1, 3, 2);
scene.add(sun);
const grid = new THREE.GridHelper(4, 40, 0x3a404a, 0x262a31);
scene.add(grid);

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();

// Confidence 0..1 to red..yellow..green.
function confColor(c, out) {
  const x = Math.max(0, Math.min(1, c));
  return out.setHSL(0.33 * x * x, 0.75, 0.5);
}
const sphereGeo = new THREE.SphereGeometry(1, 20, 14);
const cylGeo = new THREE.CylinderGeometry(1, 1, 1, 12);
cylGeo.translate(0, 0.5, 0);
cylGeo.rotateX(Math.PI / 2); // along +z from the origin: lookAt points it
const MAX_MARKERS = 64;

function makeHand(side) {
  const g = new THREE.Group();
  const joints = [], bones = [];
  for (let j = 0; j < 20; j++) {
    const m = new THREE.Mesh(sphereGeo, new THREE.MeshStandardMaterial({ color: 0x88cc88, roughness: 0.5 }));
    m.scale.setScalar(j % 4 === 3 ? 0.0045 : 0.0075);
    g.add(m);
    joints.push(m);
  }
  for (const [a, b] of state.hello.bones) {
    const m = new THREE.Mesh(cylGeo, new THREE.MeshStandardMaterial({ color: 0xc9ccd2, roughness: 0.7 }));
    g.add(m);
    bones.push({ a, b, m });
  }
  const body = new THREE.AxesHelper(0.04);
  g.add(body);
  const markers = new THREE.InstancedMesh(sphereGeo, new THREE.MeshBasicMaterial({ color: 0xffffff, transparent: true, opacity: 0.6, depthWrite: false }), MAX_MARKERS);
  markers.count = 0;
  markers.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
  g.add(markers);
  scene.add(g);
  return { side, g, joints, bones, body, markers, skin: null };
}
const skinMaterial = new THREE.MeshStandardMaterial({ color: 0xe0ac8a, roughness: 0.62, metalness: 0.0 });

const tmpA = new THREE.Vector3(), tmpB = new THREE.Vector3(), tmpC = new THREE.Color(), tmpM = new THREE.Matrix4();
const centre = new THREE.Vector3(0, 1.1, 0);
let framed = false;

function show(frame) {
  if (!state.hello || !frame) return;
  const seen = new THREE.Vector3(); let n = 0;
  frame.hands.forEach((h, k) => {
    const H = state.hands[k];
    if (!H) return;
    h.joints.forEach((p, j) => {
      H.joints[j].position.set(p[0], p[1], p[2]);
      confColor(h.confidence[Math.floor(j / 4)], H.joints[j].material.color);
    });
    for (const bn of H.bones) {
      tmpA.copy(H.joints[bn.a].position); tmpB.copy(H.joints[bn.b].position);
      const len = tmpA.distanceTo(tmpB);
      bn.m.position.copy(tmpA);
      bn.m.scale.set(0.0035, 0.0035, Math.max(len, 1e-6));
      bn.m.lookAt(tmpB);
    }
    // The skinned hand: built from the first tracked frame, then its bones follow the joints.
    const tracked = !(h.flags || []).includes('not_initialised');
    if (!H.skin && tracked) {
      H.skin = buildSkinnedHand(h.joints, H.side === 'left', skinMaterial);
      if (H.skin) H.g.add(H.skin.mesh);
    }
    const meshShown = state.view !== 'skeleton', skeletonShown = state.view !== 'mesh' || !H.skin;
    if (H.skin) H.skin.mesh.visible = meshShown && tracked && H.skin.update(h.joints);
    H.joints.forEach((m) => { m.visible = skeletonShown; });
    H.bones.forEach((bn) => { bn.m.visible = skeletonShown; });
    H.body.position.set(...h.body.p);
    H.body.quaternion.set(...h.body.q);
    H.body.visible = h.body.valid;
    // Markers: those a finger uses as white halos round its tip, the rest (ghosts, strays) grey.
    const mk = frame.markers || [];
    const count = k === 0 ? Math.min(mk.length, MAX_MARKERS) : 0; // drawn once, with the first hand
    H.markers.count = count;
    for (let i = 0; i < count; i++) {
      tmpM.makeScale(0.0065, 0.0065, 0.0065).setPosition(mk[i][0], mk[i][1], mk[i][2]);
      H.markers.setMatrixAt(i, tmpM);
      let f = -1;
      frame.hands.forEach((hh) => { (hh.marker_of_finger || []).forEach((m, ff) => { if (m === i) f = ff; }); });
      tmpC.set(f >= 0 ? 0xffffff : 0x6a7480); // a finger's marker: white halo; ghosts, other hand: grey
      H.markers.setColorAt(i, tmpC);
    }
    H.markers.instanceMatrix.needsUpdate = true;
    if (H.markers.instanceColor) H.markers.instanceColor.needsUpdate = true;
    if (h.body.valid) { seen.add(tmpA.set(...h.body.p)); n++; }
  });
  if (n) {
    seen.divideScalar(n);
    centre.lerp(seen, framed ? 0.05 : 1);
    if (!framed) {
      // Far enough to see every hand: the joints' spread around the centre sets the distance.
      let spread = 0.1;
      state.hands.forEach((H) => H.joints.forEach((m) => { spread = Math.max(spread, m.position.distanceTo(centre)); }));
      camera.position.copy(centre).add(new THREE.Vector3(0.35, 0.45, 0.8).normalize().multiplyScalar(Math.max(0.35, 2.6 * spread)));
      framed = true;
    }
    controls.target.copy(centre);
  }
}

// ---- panel -----------------------------------------------------------------------------------
// Text from the server (paths, messages) into HTML as text.
const escapeHtml = (t) => String(t).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
const fmt = (x, d = 0) => (x === undefined || x === null ? '–' : Number(x).toFixed(d));
function renderStatus() {
  const s = state.status;
  const rows = [
    ['frames in / out', s ? `${s.frames_in} / ${s.frames_out}` : '–'],
    ['dropped', s ? s.dropped : '–'],
    ['rate', s ? `${fmt(s.rate_hz)} Hz` : '–'],
    ['latency p50 / p99', s ? `${fmt(s.latency_us.p50)} / ${fmt(s.latency_us.p99)} µs` : '–'],
    ['server', s ? `${escapeHtml(s.server.app)} (NatNet ${escapeHtml(s.server.natnet)}, ${escapeHtml(s.server.transport)})` : '–'],  // the app name is the NatNet server's, any text
    ['frames shown', state.frames],
  ];
  // How much each hand's bone lengths vary (the last 30 s): a hand frame far off shows as more.
  if (s && s.hands && s.hands.some((h) => h.bones_percent !== undefined)) {
    rows.push(['bone lengths vary', s.hands.map((h) => h.bones_percent === null || h.bones_percent === undefined ? `${h.side} –`
      : `${h.side} ${fmt(h.bones_percent, 1)} %${h.bones_hold_together === false ? ' (mounting?)' : ''}`).join(', ')]);
  }
  // serve --adapt-after: where the adaptation to the wearer stands.
  if (s && s.adapt) {
    const a = s.adapt;
    const what = a.state === 'recording' ? `recording ${a.recorded_s.map((x) => fmt(x, 1)).join(', ')} of ${fmt(a.after_s)} s`
      : a.state === 'switched' ? `on the adapted model since frame ${a.switched_at_frame.join(', ')}`
      : a.state === 'failed' ? `failed: ${escapeHtml(a.error || '')}` : a.state;
    rows.push(['adapt', what]);
  }
  document.getElementById('stats').innerHTML = rows.map(([k, v]) => `<tr><td>${k}</td><td class="v">${v}</td></tr>`).join('');
}
function renderHands(frame) {
  if (!state.hello || !frame) return;
  document.getElementById('hands').innerHTML = frame.hands.map((h) => {
    const bars = state.hello.fingers.map((name, f) => {
      const c = h.confidence[f];
      const col = confColor(c, tmpC).getStyle();
      return `<div class="bar"><span class="n">${name}</span><div class="track"><div class="fill" style="width:${(100 * c).toFixed(0)}%;background:${col}"></div></div><span class="v">${c.toFixed(2)}</span></div>`;
    }).join('');
    return `<div class="hand"><b>${h.side} hand</b>${bars}<div class="flags">${(h.flags || []).join(' ')}</div></div>`;
  }).join('');
}

// ---- scrubber --------------------------------------------------------------------------------
const pos = document.getElementById('pos'), when = document.getElementById('when');
const playBtn = document.getElementById('play'), source = document.getElementById('source');
function frames() { return state.source === 'solved' && state.solved ? state.solved.frames : state.history; }
function syncSlider() {
  const fs = frames();
  pos.max = Math.max(0, fs.length - 1);
  if (state.playing && state.source === 'live') state.cursor = fs.length - 1;
  pos.value = state.cursor;
  const f = fs[state.cursor];
  if (state.source === 'live') when.textContent = state.playing ? 'live' : f ? `frame ${f.frame} (${(f.t).toFixed(2)} s)` : '';
  else when.textContent = f ? `${(f.t).toFixed(2)} / ${(fs[fs.length - 1].t).toFixed(2)} s` : '';
}
pos.addEventListener('input', () => { state.playing = false; playBtn.textContent = 'Play'; state.cursor = Number(pos.value); showCursor(); });
playBtn.addEventListener('click', () => { state.playing = !state.playing; playBtn.textContent = state.playing ? 'Pause' : 'Play'; syncSlider(); });
source.addEventListener('change', () => { state.source = source.value; state.cursor = 0; state.playing = state.source === 'live'; playBtn.textContent = state.playing ? 'Pause' : 'Play'; showCursor(); });
function showCursor() { const f = frames()[state.cursor]; show(f); renderHands(f); syncSlider(); drawTimeline(); }
document.getElementById('viewmode').addEventListener('change', (e) => { state.view = e.target.value; showCursor(); });

// ---- timeline: confidences and flags of the frames the scrubber moves through ----------------
const timeline = document.getElementById('timeline');
const tl = timeline.getContext('2d');
function drawTimeline() {
  const W = Math.max(1, timeline.clientWidth), Hh = Math.max(1, timeline.clientHeight);
  if (timeline.width !== W || timeline.height !== Hh) { timeline.width = W; timeline.height = Hh; }
  tl.fillStyle = '#1b1e24';
  tl.fillRect(0, 0, W, Hh);
  const fs = frames();
  if (!fs.length) return;
  const row = (Hh - 2) / 6;
  for (let x = 0; x < W; x++) {
    const f = fs[Math.min(fs.length - 1, Math.floor((x / W) * fs.length))];
    if (!f || !f.hands || !f.hands.length) continue;
    for (let g = 0; g < 5; g++) {
      let c = 1;
      f.hands.forEach((h) => { c = Math.min(c, h.confidence ? h.confidence[g] : 1); });
      tl.fillStyle = confColor(c, tmpC).getStyle();
      tl.fillRect(x, g * row, 1, row - 1);
    }
    const names = f.hands.flatMap((h) => h.flags || []);
    if (names.length) {
      tl.fillStyle = names.includes('not_initialised') ? '#6a7480' : '#f0a040';
      tl.fillRect(x, 5 * row, 1, row);
    }
  }
  const cx = ((state.cursor + 0.5) / fs.length) * W;
  tl.fillStyle = '#ffffff';
  tl.fillRect(Math.round(cx) - 1, 0, 2, Hh);
}
timeline.addEventListener('click', (e) => {
  const fs = frames();
  if (!fs.length) return;
  state.playing = false; playBtn.textContent = 'Play';
  state.cursor = Math.min(fs.length - 1, Math.floor((e.offsetX / timeline.clientWidth) * fs.length));
  showCursor();
});
window.addEventListener('resize', drawTimeline);

// A solved take (serve --solved FILE), if the server has one.
fetch('solved').then((r) => (r.ok ? r.json() : null)).then((take) => {
  if (!take || !state.hello) { state.pendingSolved = take; return; }
  useSolved(take);
}).catch(() => {});
function useSolved(take) {
  if (!take) return;
  state.solved = {
    rate: take.rate,
    frames: take.frames.map((j, i) => ({ frame: i, t: i / take.rate, markers: [], hands: [{ side: take.side, joints: j || Array(20).fill([0, 0, 0]), confidence: [1, 1, 1, 1, 1], flags: [], body: { p: take.body[i] ? take.body[i].slice(0, 3) : [0, 0, 0], q: take.body[i] ? take.body[i].slice(3) : [0, 0, 0, 1], valid: !!take.body[i] } }] })),
  };
  const o = document.createElement('option');
  o.value = 'solved'; o.textContent = `solved take (${take.name})`;
  source.appendChild(o);
}

// ---- WebSocket -------------------------------------------------------------------------------
function connect() {
  const ws = new WebSocket(`${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws`);
  const conn = document.getElementById('conn');
  ws.onopen = () => { conn.textContent = 'connected'; conn.className = 'ok'; };
  ws.onclose = () => { conn.textContent = 'disconnected — retrying'; conn.className = 'bad'; setTimeout(connect, 1000); };
  ws.onmessage = (ev) => {
    const msg = JSON.parse(ev.data);
    if (msg.type === 'hello') {
      if (!state.hello) {
        state.hello = msg;
        state.hands = msg.hands.map(makeHand);
        if (state.pendingSolved) useSolved(state.pendingSolved);
      }
      return;
    }
    if (msg.type !== 'frame') return;
    state.frames++;
    state.lastFrame = msg;
    if (msg.status) { state.status = msg.status; renderStatus(); }
    state.history.push(msg);
    if (state.history.length > state.historyMax) { state.history.shift(); if (!state.playing) state.cursor = Math.max(0, state.cursor - 1); }
    if (state.source === 'live' && state.playing) { show(msg); if (state.frames % 6 === 0) renderHands(msg); }
    syncSlider();
    if (state.frames % 15 === 0) drawTimeline();
  };
}
connect();
renderStatus();

let lastTick = performance.now();
renderer.setAnimationLoop((now) => {
  // Playing a solved take: advance in real time.
  if (state.source === 'solved' && state.playing && state.solved) {
    const step = Math.floor(((now - lastTick) / 1000) * state.solved.rate);
    if (step > 0) { state.cursor = (state.cursor + step) % state.solved.frames.length; lastTick = now; showCursor(); }
  } else lastTick = now;
  controls.update();
  renderer.render(scene, camera);
});
