// glTF 2.0 test scenes written in code for the browser tests (the same scenes as
// tests/support/gltf_test_scenes.h): a small GLB writer and the "heartbeat" — a unit icosphere
// "shell" and an icosphere "heart" of radius 0.5 inside it, each pulsing by one morph target that
// pushes its vertices outwards (shell by 15%, heart by 40%); clip "beat" (1 s, LINEAR): heart
// weight 0, 1, 0 at 0, 0.3, 0.6 s, shell 0, 1, 0 at 0, 0.5, 1 s.
import { icosphere } from './fixtures.mjs';

class GlbWriter {
  constructor() {
    this.json = { asset: { version: '2.0', generator: 'stippler browser tests' }, buffers: [], bufferViews: [], accessors: [], meshes: [], nodes: [], animations: [] };
    this.chunks = [];
    this.length = 0;
  }

  view(bytes, target) {
    const pad = (4 - (this.length % 4)) % 4;
    if (pad) this.chunks.push(new Uint8Array(pad));
    this.length += pad;
    const v = { buffer: 0, byteOffset: this.length, byteLength: bytes.byteLength };
    if (target) v.target = target;
    this.chunks.push(new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength));
    this.length += bytes.byteLength;
    this.json.bufferViews.push(v);
    return this.json.bufferViews.length - 1;
  }

  floats(arr, type, width, { target, minMax } = {}) {
    const a = { bufferView: this.view(Float32Array.from(arr), target), componentType: 5126, count: arr.length / width, type };
    if (minMax) {
      a.min = Array(width).fill(Infinity);
      a.max = Array(width).fill(-Infinity);
      for (let i = 0; i < arr.length; ++i) {
        const v = Math.fround(arr[i]);
        a.min[i % width] = Math.min(a.min[i % width], v);
        a.max[i % width] = Math.max(a.max[i % width], v);
      }
    }
    this.json.accessors.push(a);
    return this.json.accessors.length - 1;
  }

  indices(arr) {
    this.json.accessors.push({ bufferView: this.view(Uint32Array.from(arr), 34963), componentType: 5125, count: arr.length, type: 'SCALAR' });
    return this.json.accessors.length - 1;
  }

  // A triangle mesh with one morph target whose deltas are `push` times the positions.
  pulsingMesh(mesh, name, push) {
    const position = this.floats(mesh.position, 'VEC3', 3, { target: 34962, minMax: true });
    const delta = this.floats(Array.from(mesh.position, (v) => push * v), 'VEC3', 3, { target: 34962, minMax: true });
    const indices = this.indices(mesh.index);
    this.json.meshes.push({ name, primitives: [{ attributes: { POSITION: position }, indices, mode: 4, targets: [{ POSITION: delta }] }], weights: [0] });
    return this.json.meshes.length - 1;
  }

  node(n) {
    this.json.nodes.push(n);
    return this.json.nodes.length - 1;
  }

  // A LINEAR channel of clip `anim` on `node`.`path`.
  channel(anim, node, path, times, values, type) {
    const input = this.floats(times, 'SCALAR', 1, { minMax: true });
    const output = this.floats(values, type, { SCALAR: 1, VEC3: 3, VEC4: 4 }[type]);
    anim.samplers.push({ input, output, interpolation: 'LINEAR' });
    anim.channels.push({ sampler: anim.samplers.length - 1, target: { node, path } });
  }

  glb() {
    this.json.buffers = [{ byteLength: this.length }];
    if (this.json.animations.length === 0) delete this.json.animations;
    const bin = new Uint8Array(Math.ceil(this.length / 4) * 4);
    let at = 0;
    for (const c of this.chunks) {
      bin.set(c, at);
      at += c.byteLength;
    }
    let text = JSON.stringify(this.json);
    while (text.length % 4) text += ' ';
    const json = new TextEncoder().encode(text);
    const out = new Uint8Array(12 + 8 + json.byteLength + 8 + bin.byteLength);
    const dv = new DataView(out.buffer);
    dv.setUint32(0, 0x46546c67, true);
    dv.setUint32(4, 2, true);
    dv.setUint32(8, out.byteLength, true);
    dv.setUint32(12, json.byteLength, true);
    dv.setUint32(16, 0x4e4f534a, true);
    out.set(json, 20);
    const b = 20 + json.byteLength;
    dv.setUint32(b, bin.byteLength, true);
    dv.setUint32(b + 4, 0x004e4942, true);
    out.set(bin, b + 8);
    return out;
  }
}

export const HEART = { shellPush: 0.15, heartPush: 0.4, heartScale: 0.5, shellKeys: [[0, 0.5, 1], [0, 1, 0]], heartKeys: [[0, 0.3, 0.6], [0, 1, 0]] };

// The morph weight of a LINEAR channel with keys [times, values] at time t (clamped).
export function linearWeight([times, values], t) {
  if (t <= times[0]) return values[0];
  for (let i = 0; i + 1 < times.length; ++i)
    if (t <= times[i + 1]) {
      const u = (t - Math.fround(times[i])) / (Math.fround(times[i + 1]) - Math.fround(times[i]));
      return (1 - u) * values[i] + u * values[i + 1];
    }
  return values[values.length - 1];
}

// The input meshes of the heartbeat (float32 positions as written) and its GLB bytes.
export function heartbeat() {
  const shell = icosphere(3);
  const h = icosphere(2);
  const heart = { position: h.position.map((v) => HEART.heartScale * v), index: h.index };
  const w = new GlbWriter();
  const shellNode = w.node({ name: 'shell', mesh: w.pulsingMesh(shell, 'shell_mesh', HEART.shellPush) });
  const heartNode = w.node({ name: 'heart', mesh: w.pulsingMesh(heart, 'heart_mesh', HEART.heartPush) });
  const beat = { name: 'beat', samplers: [], channels: [] };
  w.channel(beat, heartNode, 'weights', ...HEART.heartKeys, 'SCALAR');
  w.channel(beat, shellNode, 'weights', ...HEART.shellKeys, 'SCALAR');
  w.json.animations.push(beat);
  w.json.scenes = [{ nodes: [shellNode, heartNode] }];
  w.json.scene = 0;
  return { bytes: w.glb(), meshes: { shell, heart } };
}
