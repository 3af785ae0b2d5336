// The scene viewer's pure parts: the scene.glb reader (and what it refuses), the float64 pose
// (channels, morphs, skins) against values worked out by hand, and the URL state.
import { describe, expect, it } from 'vitest';
import { readSceneGlb } from '../src/scene/gltf';
import { evaluatePose, fillCorners, twiceAreas } from '../src/scene/pose';
import { advance, parseSceneState, serializeSceneState } from '../src/scene/scene_state';

/* eslint-disable @typescript-eslint/no-explicit-any */
// A minimal GLB writer: accessors of float32 / uint32 / uint16 data in one buffer.
class Glb {
  json: any = { asset: { version: '2.0' }, buffers: [{}], bufferViews: [], accessors: [], meshes: [], nodes: [], animations: [] };
  private parts: Uint8Array[] = [];
  private length = 0;

  add(data: Float32Array | Uint32Array | Uint16Array, type: string, componentType: number): number {
    const bytes = new Uint8Array(data.buffer.slice(0));
    this.json.bufferViews.push({ buffer: 0, byteOffset: this.length, byteLength: bytes.byteLength });
    this.parts.push(bytes);
    this.length += bytes.byteLength + ((4 - (bytes.byteLength % 4)) % 4);
    if (bytes.byteLength % 4) this.parts.push(new Uint8Array((4 - (bytes.byteLength % 4)) % 4));
    const width = { SCALAR: 1, VEC3: 3, VEC4: 4, MAT4: 16 }[type]!;
    this.json.accessors.push({ bufferView: this.json.bufferViews.length - 1, componentType, count: data.length / width, type });
    return this.json.accessors.length - 1;
  }
  f(v: number[], type: string): number {
    return this.add(Float32Array.from(v), type, 5126);
  }

  bytes(): Uint8Array {
    this.json.buffers[0].byteLength = this.length;
    let text = JSON.stringify(this.json);
    while (text.length % 4) text += ' ';
    const json = new TextEncoder().encode(text);
    const out = new Uint8Array(28 + json.byteLength + this.length);
    const dv = new DataView(out.buffer);
    dv.setUint32(0, 0x46546c67, true);
    dv.setUint32(4, 2, true);
    dv.setUint32(8, out.byteLength, true);
    dv.setUint32(12, json.byteLength, true);
    dv.setUint32(16, 0x4e4f534a, true);
    out.set(json, 20);
    dv.setUint32(20 + json.byteLength, this.length, true);
    dv.setUint32(24 + json.byteLength, 0x004e4942, true);
    let at = 28 + json.byteLength;
    for (const p of this.parts) {
      out.set(p, at);
      at += p.byteLength;
    }
    return out;
  }
}

// Triangle (0,0,0), (1,0,0), (0,1,0) on node "mover" with one morph target (+z by 1) and clips
// translating it through keys at 0, 1, 3 s: "linear", "step", "cubic" (tangents as
// tests/support/gltf_test_scenes.h make_keyed_triangle), and "morph" (weight 0 -> 1 over 1 s).
function keyedTriangle(): Glb {
  const g = new Glb();
  const pos = g.f([0, 0, 0, 1, 0, 0, 0, 1, 0], 'VEC3');
  const delta = g.f([0, 0, 1, 0, 0, 1, 0, 0, 1], 'VEC3');
  const idx = g.add(Uint32Array.from([0, 1, 2]), 'SCALAR', 5125);
  g.json.meshes.push({ name: 'tri', primitives: [{ attributes: { POSITION: pos }, indices: idx, targets: [{ POSITION: delta }] }], weights: [0] });
  g.json.nodes.push({ name: 'mover', mesh: 0 });
  const times = g.f([0, 1, 3], 'SCALAR');
  const values = g.f([0, 0, 0, 1, 0, 0, 1, 2, 0], 'VEC3');
  const cubic = g.f([0, 0, 0, 0, 0, 0, 2, 0, 0, 1, 1, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1, 2, 0, 0, 0, 0], 'VEC3');
  const clip = (name: string, output: number, interpolation: string, path = 'translation', input = times) => ({ name, samplers: [{ input, output, interpolation }], channels: [{ sampler: 0, target: { node: 0, path } }] });
  g.json.animations.push(clip('linear', values, 'LINEAR'), clip('step', values, 'STEP'), clip('cubic', cubic, 'CUBICSPLINE'), clip('morph', g.f([0, 1], 'SCALAR'), 'LINEAR', 'weights', g.f([0, 1], 'SCALAR')));
  return g;
}

const vertex = (p: Float64Array, v: number) => [p[3 * v], p[3 * v + 1], p[3 * v + 2]];

describe('scene.glb reader and pose', () => {
  const s = readSceneGlb(keyedTriangle().bytes());

  it('reads meshes, nodes and clips by name with their durations', () => {
    expect(s.meshes).toHaveLength(1);
    expect(s.meshNode).toEqual([0]);
    expect(s.clips.map((c) => [c.name, c.duration])).toEqual([['linear', 3], ['step', 3], ['cubic', 3], ['morph', 1]]);
  });

  it('samples LINEAR, STEP and CUBICSPLINE translations, clamped to the keys', () => {
    expect(vertex(evaluatePose(s, 0, 0.5).positions[0], 0)).toEqual([0.5, 0, 0]);
    expect(vertex(evaluatePose(s, 0, 2).positions[0], 0)).toEqual([1, 1, 0]);
    expect(vertex(evaluatePose(s, 0, 9).positions[0], 1)).toEqual([2, 2, 0]);
    expect(vertex(evaluatePose(s, 1, 0.99).positions[0], 0)).toEqual([0, 0, 0]);
    expect(vertex(evaluatePose(s, 1, 1).positions[0], 0)).toEqual([1, 0, 0]);
    // Hermite at u = 0.5 between key 0 (value 0, out-tangent (2,0,0)) and key 1 (value (1,0,0),
    // in-tangent (1,1,0)), dt = 1: 0.5 * p1 + 0.125 * (m0 - m1) = (0.625, -0.125, 0).
    const c = vertex(evaluatePose(s, 2, 0.5).positions[0], 0);
    expect(c[0]).toBeCloseTo(0.625, 12);
    expect(c[1]).toBeCloseTo(-0.125, 12);
  });

  it('applies morph weights, and the rest pose uses the default weights', () => {
    expect(vertex(evaluatePose(s, 3, 0.25).positions[0], 2)).toEqual([0, 1, 0.25]);
    expect(vertex(evaluatePose(s, -1, 0).positions[0], 2)).toEqual([0, 1, 0]);
  });

  it('packs the deformed corners as deform.vert reads them, twice the rest area in texel 0 w', () => {
    const rest = twiceAreas(s, evaluatePose(s, -1, 0));
    expect(Array.from(rest)).toEqual([1]);
    const out = new Float32Array(12 * 1024);
    fillCorners(s, evaluatePose(s, 0, 0.5), rest, out);
    expect(Array.from(out.subarray(0, 12))).toEqual([0.5, 0, 0, 1, 1.5, 0, 0, 0, 0.5, 1, 0, 0]);
  });

  it('skins with world(joint) * inverseBind and slerps rotations', () => {
    const g = new Glb();
    const pos = g.f([0, 2, 0, 1, 2, 0, 0, 3, 0], 'VEC3');
    const idx = g.add(Uint32Array.from([0, 1, 2]), 'SCALAR', 5125);
    const joints = g.add(Uint16Array.from([1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0]), 'VEC4', 5123);
    const weights = g.f([1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0], 'VEC4');
    // Joint 1 at y = 1 (child of joint 0 at the origin): inverse bind translates by -1 in y.
    const ibm = g.f([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1], 'MAT4');
    g.json.meshes.push({ primitives: [{ attributes: { POSITION: pos, JOINTS_0: joints, WEIGHTS_0: weights }, indices: idx }] });
    g.json.nodes.push({ name: 'root', children: [1] }, { name: 'tip', translation: [0, 1, 0] }, { name: 'skinned', mesh: 0, skin: 0 });
    g.json.skins = [{ joints: [0, 1], inverseBindMatrices: ibm }];
    const h = Math.SQRT1_2;
    g.json.animations.push({ name: 'bend', samplers: [{ input: g.f([0, 1], 'SCALAR'), output: g.f([0, 0, 0, 1, 0, 0, h, h], 'VEC4'), interpolation: 'LINEAR' }], channels: [{ sampler: 0, target: { node: 1, path: 'rotation' } }] });
    const sk = readSceneGlb(g.bytes());
    // At t = 1 joint 1 is turned 90 degrees about +z: (0, 2, 0) -> (-1, 1, 0); at t = 0.5, 45.
    const end = vertex(evaluatePose(sk, 0, 1).positions[0], 0);
    [-1, 1, 0].forEach((v, i) => expect(end[i]).toBeCloseTo(v, 6));
    const mid = vertex(evaluatePose(sk, 0, 0.5).positions[0], 0);
    [-h, 1 + h, 0].forEach((v, i) => expect(mid[i]).toBeCloseTo(v, 6));
  });
});

describe('scene.glb refusals name the problem', () => {
  const bytesOf = (edit: (g: Glb) => void) => {
    const g = keyedTriangle();
    edit(g);
    return g.bytes();
  };

  it('refuses bad headers and chunk lengths that lie', () => {
    const good = keyedTriangle().bytes();
    const badMagic = good.slice();
    badMagic[0] = 0;
    expect(() => readSceneGlb(badMagic)).toThrow(/magic/);
    const lying = good.slice();
    new DataView(lying.buffer).setUint32(12, 1 << 30, true);
    expect(() => readSceneGlb(lying)).toThrow(/chunk runs past/);
  });

  it('refuses accessors beyond their buffer, indices beyond the vertices and node cycles', () => {
    expect(() => readSceneGlb(bytesOf((g) => (g.json.accessors[0].count = 1000)))).toThrow(/runs past its buffer/);
    expect(() => readSceneGlb(bytesOf((g) => (g.json.accessors[0].count = 2)))).toThrow(/index 2 beyond 2 vertices/);
    expect(() => readSceneGlb(bytesOf((g) => g.json.nodes.push({ children: [2] }, { children: [1] })))).toThrow(/bad child|cycle/);
    expect(() => readSceneGlb(bytesOf((g) => (g.json.animations[0].channels[0].target.node = 7)))).toThrow(/bad sampler or node/);
  });
});

describe('scene URL state', () => {
  const info = { objects: [{ name: 'shell' }, { name: 'heart' }], clips: [{ name: 'beat', duration: 1 }, { name: 'rest', duration: 2 }] };

  it('round-trips clip, time, playing, speed and styles; bad values fall back', () => {
    const s = { clip: 1, time: 0.75, playing: true, speed: 2, styles: ['transparent', 'shaded'] as const };
    const q = new URLSearchParams();
    serializeSceneState({ ...s, styles: [...s.styles] }, info, q);
    expect(parseSceneState(q, info)).toEqual({ ...s, styles: [...s.styles] });
    const bad = parseSceneState(new URLSearchParams('clip=nope&t=99&speed=-1&style=glass,hidden,extra'), info);
    expect(bad).toEqual({ clip: 0, time: 1, playing: false, speed: 1, styles: ['stippled', 'hidden'] });
    expect(parseSceneState(new URLSearchParams('play=1'), { objects: info.objects, clips: [] }).playing).toBe(false);
  });

  it("takes each object's default style from scene.json; the URL overrides it and keeps only differences", () => {
    const built = { ...info, objects: [{ name: 'shell', style: 'transparent' }, { name: 'heart', style: 'glowing' }] };
    expect(parseSceneState(new URLSearchParams(''), built).styles).toEqual(['transparent', 'stippled']);
    expect(parseSceneState(new URLSearchParams('style=hidden'), built).styles).toEqual(['hidden', 'stippled']);
    expect(parseSceneState(new URLSearchParams('style=,shaded'), built).styles).toEqual(['transparent', 'shaded']);
    const same = new URLSearchParams();
    serializeSceneState({ clip: 0, time: 0, playing: false, speed: 1, styles: ['transparent', 'stippled'] }, built, same);
    expect(same.has('style')).toBe(false);
    const back = new URLSearchParams();
    serializeSceneState({ clip: 0, time: 0, playing: false, speed: 1, styles: ['stippled', 'stippled'] }, built, back);
    expect(parseSceneState(back, built).styles).toEqual(['stippled', 'stippled']);
  });

  it('loops the clip while playing', () => {
    expect(advance(0.9, 0.2, 1, 1)).toBeCloseTo(0.1, 12);
    expect(advance(0.5, 0.1, 2, 1)).toBeCloseTo(0.7, 12);
    expect(advance(0.5, 0.1, 1, 0)).toBe(0);
  });
});
