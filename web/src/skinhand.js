// A hand people recognise: a skinned mesh (a palm and five fingers, made here, no downloaded
// model) whose bones follow the solved joints. Built once per hand from the first tracked
// frame (its segment lengths and palm), then each frame only moves the bones; three.js skins
// the vertices on the GPU.
//
// Bone frames as the OSC output's (docs/osc.md, src/core/joint_frames.cpp): x along the
// segment towards the next joint, y towards the back of the hand, z = x × y; the twist about a
// segment comes from the knuckle line (Index_MCP → Pinky_MCP, reversed for a left hand).
import * as THREE from 'three';

const SEGMENTS = 15;      // 3 per finger: base→2nd joint, 2nd→3rd, 3rd→tip
const PALM = SEGMENTS;    // the palm's bone comes after the segments'
const AROUND = 12;        // vertices round a finger
const RINGS = 7;          // rings along a segment
const CAP = 4;            // rings of the fingertip's cap

const _x = new THREE.Vector3(), _y = new THREE.Vector3(), _z = new THREE.Vector3();
const _k = new THREE.Vector3(), _n = new THREE.Vector3(), _m = new THREE.Matrix4();

function v3(p) { return new THREE.Vector3(p[0], p[1], p[2]); }

// Frames of the 15 segments and the palm from 20 joints ([x, y, z] each); false when the
// joints are degenerate (a hand not tracked yet).
export function boneFrames(J, left, pos, quat) {
  _k.set(J[16][0] - J[4][0], J[16][1] - J[4][1], J[16][2] - J[4][2]);
  if (left) _k.negate();
  if (!(_k.lengthSq() > 1e-8)) return false;
  _k.normalize();
  // Dorsal normal of the palm: knuckle line × (thumb base → middle MCP).
  _n.set(J[8][0] - J[0][0], J[8][1] - J[0][1], J[8][2] - J[0][2]);
  _n.crossVectors(_k, _n);
  const haveN = _n.lengthSq() > 1e-10;
  if (haveN) _n.normalize();
  for (let f = 0; f < 5; f++) {
    for (let s = 0; s < 3; s++) {
      const i = 3 * f + s, a = J[4 * f + s], b = J[4 * f + s + 1];
      pos[i].set(a[0], a[1], a[2]);
      _x.set(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
      const len = _x.length();
      if (!(len > 1e-6)) { quat[i].copy(i % 3 ? quat[i - 1] : quat[PALM]); continue; }
      _x.divideScalar(len);
      _z.copy(_k).addScaledVector(_x, -_k.dot(_x));
      if (_z.length() > 0.25) {
        _z.normalize();
        _y.crossVectors(_z, _x);
      } else if (haveN) {
        _y.copy(_n).addScaledVector(_x, -_n.dot(_x)).normalize();
        _z.crossVectors(_x, _y);
      } else continue;
      quat[i].setFromRotationMatrix(_m.makeBasis(_x, _y, _z));
    }
  }
  // The palm: origin at the middle finger's MCP, y dorsal, z along the knuckle line, x forward.
  pos[PALM].set(J[8][0], J[8][1], J[8][2]);
  if (haveN) {
    _y.copy(_n);
    _z.copy(_k).addScaledVector(_y, -_k.dot(_y)).normalize();
    _x.crossVectors(_y, _z);
    quat[PALM].setFromRotationMatrix(_m.makeBasis(_x, _y, _z));
  }
  return true;
}

// The mesh, in the rest pose of joints J. Returns { mesh, bones, update(J) }.
export function buildSkinnedHand(J, left, material) {
  const bones = [], pos = [], quat = [];
  for (let i = 0; i <= PALM; i++) { bones.push(new THREE.Bone()); pos.push(new THREE.Vector3()); quat.push(new THREE.Quaternion()); }
  if (!boneFrames(J, left, pos, quat)) return null;
  const rest = bones.map((b, i) => new THREE.Matrix4().compose(pos[i], quat[i], new THREE.Vector3(1, 1, 1)));
  const width = v3(J[4]).distanceTo(v3(J[16]));  // knuckle width: the hand's size
  const vertices = [], skinIndex = [], skinWeight = [], index = [];
  const add = (local, restM, bonesW) => {
    const p = local.clone().applyMatrix4(restM);
    vertices.push(p.x, p.y, p.z);
    const idx = [0, 0, 0, 0], w = [0, 0, 0, 0];
    bonesW.slice(0, 4).forEach(([b, ww], k) => { idx[k] = b; w[k] = ww; });
    skinIndex.push(...idx);
    skinWeight.push(...w);
    return vertices.length / 3 - 1;
  };

  // A ball at a joint, on the segment that starts there: it fills the outside of a bent joint,
  // where the two segments' tubes part.
  const ball = (restM, r, weights) => {
    const LAT = 8, first = vertices.length / 3;
    for (let a = 0; a <= LAT; a++) {
      const phi = (a / LAT) * Math.PI;
      for (let u = 0; u < AROUND; u++) {
        const th = (u / AROUND) * Math.PI * 2;
        add(new THREE.Vector3(r * Math.cos(phi), r * Math.sin(phi) * Math.cos(th), 1.08 * r * Math.sin(phi) * Math.sin(th)), restM, weights);
      }
    }
    for (let a = 0; a < LAT; a++)
      for (let u = 0; u < AROUND; u++) {
        const p0 = first + a * AROUND + u, p1 = first + a * AROUND + ((u + 1) % AROUND);
        const q0 = p0 + AROUND, q1 = p1 + AROUND;
        index.push(p0, q0, p1, p1, q0, q1);  // counter-clockwise seen from outside
      }
  };

  // Fingers: tapered tubes, blended with the neighbouring bones near each joint.
  const radius = [0.19, 0.165, 0.17, 0.16, 0.135];  // × knuckle width, at the finger's base
  for (let f = 0; f < 5; f++) {
    for (let s = 0; s < 3; s++) {
      const i = 3 * f + s;
      const a = v3(J[4 * f + s]), b = v3(J[4 * f + s + 1]);
      const L = Math.max(a.distanceTo(b), 1e-3);
      const parent = s === 0 ? PALM : i - 1, child = s < 2 ? i + 1 : -1;
      const r0 = radius[f] * width * (1 - 0.1 * s), r1 = radius[f] * width * (0.9 - 0.1 * s);
      ball(rest[i], r0 * 0.98, [[i, 1]]);
      const rings = [];
      const ringCount = RINGS + (s === 2 ? CAP : 0);
      for (let q = 0; q < ringCount; q++) {
        let x, r, t;
        if (q < RINGS) { t = q / (RINGS - 1); x = t * L; r = r0 + (r1 - r0) * t; }
        else { const phi = ((q - RINGS + 1) / CAP) * (Math.PI / 2); t = 1; x = L + r1 * Math.sin(phi); r = r1 * Math.cos(phi); }
        const wp = t < 0.2 ? 0.5 * (1 - t / 0.2) : 0;
        const wc = child >= 0 && t > 0.8 ? 0.5 * ((t - 0.8) / 0.2) : 0;
        const weights = [[i, 1 - wp - wc]];
        if (wp > 0) weights.push([parent, wp]);
        if (wc > 0) weights.push([child, wc]);
        const ring = [];
        for (let u = 0; u < AROUND; u++) {
          const th = (u / AROUND) * Math.PI * 2;
          // Flatter on the palm side: fingers are not round.
          ring.push(add(new THREE.Vector3(x, r * Math.cos(th), 1.08 * r * Math.sin(th)), rest[i], weights));
        }
        rings.push(ring);
      }
      for (let q = 0; q + 1 < rings.length; q++)
        for (let u = 0; u < AROUND; u++) {
          const a0 = rings[q][u], a1 = rings[q][(u + 1) % AROUND], b0 = rings[q + 1][u], b1 = rings[q + 1][(u + 1) % AROUND];
          index.push(a0, a1, b0, a1, b1, b0);  // counter-clockwise seen from outside
        }
    }
  }

  // The palm: a slab through the finger bases and a wrist line, skinned to the palm's bone
  // (the bases blended with their fingers' first segments).
  const palmInv = rest[PALM].clone().invert();
  const local = (p) => v3(p).applyMatrix4(palmInv);
  const m = [local(J[4]), local(J[8]), local(J[12]), local(J[16])];
  const thumb = local(J[0]);
  const back = -1.05 * width;  // wrist line, behind the knuckles
  const rim = [
    [m[0], [[PALM, 0.6], [3, 0.4]]], [m[1], [[PALM, 0.6], [6, 0.4]]], [m[2], [[PALM, 0.6], [9, 0.4]]], [m[3], [[PALM, 0.6], [12, 0.4]]],
    [new THREE.Vector3(back * 0.6, 0, m[3].z + 0.1 * width), [[PALM, 1]]],
    [new THREE.Vector3(back, 0, 0.35 * width), [[PALM, 1]]],
    [new THREE.Vector3(back, 0, -0.35 * width), [[PALM, 1]]],
    [thumb, [[PALM, 0.6], [0, 0.4]]],
  ];
  const half = 0.17 * width;  // half the palm's thickness
  const top = [], bottom = [];
  const c = rim.reduce((acc, [p]) => acc.add(p), new THREE.Vector3()).divideScalar(rim.length);
  const cTop = add(new THREE.Vector3(c.x, half, c.z), rest[PALM], [[PALM, 1]]);
  const cBot = add(new THREE.Vector3(c.x, -half * 1.2, c.z), rest[PALM], [[PALM, 1]]);
  for (const [p, w] of rim) {
    top.push(add(new THREE.Vector3(p.x, p.y + half, p.z), rest[PALM], w));
    bottom.push(add(new THREE.Vector3(p.x, p.y - half * 1.2, p.z), rest[PALM], w));
  }
  for (let q = 0; q < rim.length; q++) {
    const q1 = (q + 1) % rim.length;
    index.push(cTop, top[q1], top[q], cBot, bottom[q], bottom[q1]);
    index.push(top[q], top[q1], bottom[q], bottom[q], top[q1], bottom[q1]);
  }

  const geo = new THREE.BufferGeometry();
  geo.setAttribute('position', new THREE.Float32BufferAttribute(vertices, 3));
  geo.setAttribute('skinIndex', new THREE.Uint16BufferAttribute(skinIndex, 4));
  geo.setAttribute('skinWeight', new THREE.Float32BufferAttribute(skinWeight, 4));
  geo.setIndex(index);
  geo.computeVertexNormals();
  const mesh = new THREE.SkinnedMesh(geo, material);
  mesh.frustumCulled = false;  // the bounds are the rest pose's; the hand moves
  // Flat bones under the mesh (which stays at the origin): each bone's pose is a world pose.
  bones.forEach((b, i) => { b.position.copy(pos[i]); b.quaternion.copy(quat[i]); mesh.add(b); });
  mesh.updateMatrixWorld(true);
  mesh.bind(new THREE.Skeleton(bones));
  return {
    mesh, bones, width,
    update(joints) {
      if (!boneFrames(joints, left, pos, quat)) return false;
      bones.forEach((b, i) => { b.position.copy(pos[i]); b.quaternion.copy(quat[i]); });
      return true;
    },
  };
}
