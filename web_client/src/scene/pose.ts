// The pose of a scene at time t of a clip, in float64 — the same rules as the C++ reference
// (worker/scene/scene_eval.h): STEP / LINEAR (slerp for rotations) / CUBICSPLINE (glTF appendix C,
// rotations normalized) samples clamped to the keys, world = parent * local (a node's matrix is
// kept unless a channel animates it), vertices = rest + weighted morph deltas, then skinned with
// world(joint) * inverseBind, or moved by the node's world when rigid.
import type { SceneChannel, SceneGlb } from './gltf';

type M4 = Float64Array; // column-major

function mul(a: M4, b: M4): M4 {
  const o = new Float64Array(16);
  for (let c = 0; c < 4; ++c)
    for (let r = 0; r < 4; ++r) {
      let s = 0;
      for (let k = 0; k < 4; ++k) s += a[k * 4 + r] * b[c * 4 + k];
      o[c * 4 + r] = s;
    }
  return o;
}

function compose(t: ArrayLike<number>, q: ArrayLike<number>, s: ArrayLike<number>): M4 {
  const [x, y, z, w] = [q[0], q[1], q[2], q[3]];
  const m = new Float64Array(16);
  m[0] = (1 - 2 * (y * y + z * z)) * s[0];
  m[1] = 2 * (x * y + z * w) * s[0];
  m[2] = 2 * (x * z - y * w) * s[0];
  m[4] = 2 * (x * y - z * w) * s[1];
  m[5] = (1 - 2 * (x * x + z * z)) * s[1];
  m[6] = 2 * (y * z + x * w) * s[1];
  m[8] = 2 * (x * z + y * w) * s[2];
  m[9] = 2 * (y * z - x * w) * s[2];
  m[10] = (1 - 2 * (x * x + y * y)) * s[2];
  m[12] = t[0];
  m[13] = t[1];
  m[14] = t[2];
  m[15] = 1;
  return m;
}

function normalize(q: number[]): number[] {
  const l = Math.hypot(q[0], q[1], q[2], q[3]);
  return l > 0 ? q.map((v) => v / l) : [0, 0, 0, 1];
}

function slerp(a: ArrayLike<number>, b: ArrayLike<number>, u: number): number[] {
  let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  const sign = d < 0 ? -1 : 1;
  d = Math.abs(d);
  if (d > 0.9995) return normalize([0, 1, 2, 3].map((i) => (1 - u) * a[i] + u * sign * b[i]));
  const th = Math.acos(d);
  const s0 = Math.sin((1 - u) * th) / Math.sin(th);
  const s1 = (sign * Math.sin(u * th)) / Math.sin(th);
  return [0, 1, 2, 3].map((i) => s0 * a[i] + s1 * b[i]);
}

// The channel's value at `time` (width numbers).
export function sampleChannel(ch: SceneChannel, time: number): number[] {
  const { times, values, width } = ch;
  const n = times.length;
  const cubic = ch.interpolation === 'CUBICSPLINE';
  const stride = width * (cubic ? 3 : 1);
  const at = cubic ? width : 0;
  let k = 0;
  while (k + 1 < n && times[k + 1] <= time) ++k;
  const v0 = k * stride;
  let out: number[];
  if (k + 1 >= n || time <= times[0] || ch.interpolation === 'STEP') {
    out = Array.from(values.subarray(v0 + at, v0 + at + width));
  } else {
    const v1 = v0 + stride;
    const dt = times[k + 1] - times[k];
    const u = (time - times[k]) / dt;
    if (cubic) {
      const u2 = u * u;
      const u3 = u2 * u;
      const h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
      out = [];
      for (let i = 0; i < width; ++i)
        out.push(h00 * values[v0 + width + i] + h10 * dt * values[v0 + 2 * width + i] + h01 * values[v1 + width + i] + h11 * dt * values[v1 + i]);
    } else if (ch.path === 'rotation') {
      out = slerp(values.subarray(v0, v0 + 4), values.subarray(v1, v1 + 4), u);
    } else {
      out = [];
      for (let i = 0; i < width; ++i) out.push((1 - u) * values[v0 + i] + u * values[v1 + i]);
    }
  }
  return ch.path === 'rotation' ? normalize(out) : out;
}

export interface Pose {
  positions: Float64Array[]; // per mesh (object), 3 per vertex, world space
}

// clip < 0: the rest pose.
export function evaluatePose(s: SceneGlb, clip: number, time: number): Pose {
  const t = s.nodes.map((n) => [...n.translation]);
  const r = s.nodes.map((n) => [...n.rotation]);
  const sc = s.nodes.map((n) => [...n.scale]);
  const animated = new Uint8Array(s.nodes.length);
  const weights = s.meshes.map((m) => [...m.defaultWeights]);
  if (clip >= 0 && clip < s.clips.length)
    for (const ch of s.clips[clip].channels) {
      const v = sampleChannel(ch, time);
      if (ch.path === 'weights') {
        s.meshNode.forEach((node, k) => {
          if (node === ch.node) for (let i = 0; i < v.length && i < weights[k].length; ++i) weights[k][i] = v[i];
        });
        continue;
      }
      (ch.path === 'translation' ? t : ch.path === 'rotation' ? r : sc)[ch.node] = v;
      animated[ch.node] = 1;
    }
  const world: M4[] = new Array<M4>(s.nodes.length);
  for (const i of s.order) {
    const n = s.nodes[i];
    const local = n.matrix && !animated[i] ? Float64Array.from(n.matrix) : compose(t[i], r[i], sc[i]);
    world[i] = n.parent < 0 ? local : mul(world[n.parent], local);
  }
  const positions = s.meshes.map((m, k) => {
    const node = s.nodes[s.meshNode[k]];
    const nv = m.position.length / 3;
    const out = new Float64Array(3 * nv);
    const skin = node.skin >= 0 ? s.skins[node.skin] : null;
    const joint = skin ? skin.joints.map((j, i) => mul(world[j], skin.inverseBind[i])) : [];
    const wm = world[s.meshNode[k]];
    const w = weights[k];
    for (let v = 0; v < nv; ++v) {
      let x = m.position[3 * v], y = m.position[3 * v + 1], z = m.position[3 * v + 2];
      for (let i = 0; i < m.targets.length; ++i) {
        if (w[i] === 0) continue;
        x += w[i] * m.targets[i][3 * v];
        y += w[i] * m.targets[i][3 * v + 1];
        z += w[i] * m.targets[i][3 * v + 2];
      }
      if (!skin || !m.joints || !m.weights) {
        out[3 * v] = wm[0] * x + wm[4] * y + wm[8] * z + wm[12];
        out[3 * v + 1] = wm[1] * x + wm[5] * y + wm[9] * z + wm[13];
        out[3 * v + 2] = wm[2] * x + wm[6] * y + wm[10] * z + wm[14];
        continue;
      }
      for (let c = 0; c < 4; ++c) {
        const wt = m.weights[4 * v + c];
        if (wt === 0) continue;
        const j = joint[m.joints[4 * v + c]];
        out[3 * v] += wt * (j[0] * x + j[4] * y + j[8] * z + j[12]);
        out[3 * v + 1] += wt * (j[1] * x + j[5] * y + j[9] * z + j[13]);
        out[3 * v + 2] += wt * (j[2] * x + j[6] * y + j[10] * z + j[14]);
      }
    }
    return out;
  });
  return { positions };
}

// The GPU layout of deform.vert's u_corners: 4 floats per corner, 3 corners per face, faces of all
// objects in order (face offsets faceBegin), rows of 1024 faces (3072 texels), so face f corner c
// is texel 3f + c of the linear array. Texel 0's w holds twice the face's rest area (restTwice).
export const CORNER_COLUMNS = 1024;

export function fillCorners(s: SceneGlb, pose: Pose, restTwice: Float32Array, out: Float32Array): void {
  let f = 0;
  s.meshes.forEach((m, k) => {
    const p = pose.positions[k];
    for (let t = 0; t < m.index.length; t += 3, ++f) {
      for (let c = 0; c < 3; ++c) {
        const v = m.index[t + c];
        const o = 12 * f + 4 * c;
        out[o] = p[3 * v];
        out[o + 1] = p[3 * v + 1];
        out[o + 2] = p[3 * v + 2];
        out[o + 3] = c === 0 ? restTwice[f] : 0;
      }
    }
  });
}

// Twice the area of every face (all objects in order) in `pose`.
export function twiceAreas(s: SceneGlb, pose: Pose): Float32Array {
  const n = s.meshes.reduce((a, m) => a + m.index.length / 3, 0);
  const out = new Float32Array(n);
  let f = 0;
  s.meshes.forEach((m, k) => {
    const p = pose.positions[k];
    for (let t = 0; t < m.index.length; t += 3, ++f) {
      const [a, b, c] = [m.index[t], m.index[t + 1], m.index[t + 2]];
      const ux = p[3 * b] - p[3 * a], uy = p[3 * b + 1] - p[3 * a + 1], uz = p[3 * b + 2] - p[3 * a + 2];
      const vx = p[3 * c] - p[3 * a], vy = p[3 * c + 1] - p[3 * a + 1], vz = p[3 * c + 2] - p[3 * a + 2];
      out[f] = Math.hypot(uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx);
    }
  });
  return out;
}
