// Reader of a scene result's scene.glb (proto/scene-format.md, "scene.glb"): the nodes, one mesh
// per object (triangle f = face f of objects/<k>/hierarchy.drc), skins, morph targets and clips.
// The file comes from our server, but it is still read as untrusted bytes: every length, offset,
// count and index is checked against what holds it before it is used. Meshes may be
// KHR_draco_mesh_compression (version 2): their payloads are decoded by the caller's decoder and
// checked against the accessors as any accessor is.

import type { DecodedPrimitive, DracoAttributeRequest } from '../draco/gltf_primitive';

export type Interpolation = 'LINEAR' | 'STEP' | 'CUBICSPLINE';
export type ChannelPath = 'translation' | 'rotation' | 'scale' | 'weights';

export interface SceneNode {
  parent: number; // -1 for a root
  translation: number[];
  rotation: number[]; // quaternion x, y, z, w
  scale: number[];
  matrix: number[] | null; // column-major, when the file gives a matrix instead of TRS
  mesh: number;
  skin: number;
}

export interface SceneMesh {
  name: string;
  position: Float32Array; // 3 per vertex, the mesh's own space
  index: Uint32Array; // 3 per triangle: face f of the object's hierarchy
  joints: Uint16Array | null; // 4 per vertex
  weights: Float32Array | null; // 4 per vertex
  targets: Float32Array[]; // morph target position deltas, 3 per vertex each
  defaultWeights: number[];
}

export interface SceneSkin {
  joints: number[];
  inverseBind: Float64Array[]; // column-major 4x4 per joint
}

export interface SceneChannel {
  node: number;
  path: ChannelPath;
  interpolation: Interpolation;
  times: Float32Array;
  values: Float32Array; // width per key (x3 for CUBICSPLINE: in-tangent, value, out-tangent)
  width: number;
}

export interface SceneClip {
  name: string;
  duration: number;
  channels: SceneChannel[];
}

export interface SceneGlb {
  nodes: SceneNode[];
  order: number[]; // nodes, parents before children
  meshes: SceneMesh[];
  meshNode: number[]; // meshes[k] is drawn by node meshNode[k]
  skins: SceneSkin[];
  clips: SceneClip[];
}

export class GltfError extends Error {
  constructor(message: string) {
    super(`scene.glb: ${message}`);
    this.name = 'GltfError';
  }
}

/* eslint-disable @typescript-eslint/no-explicit-any */
type Json = any;

const COMPONENT_BYTES: Record<number, number> = { 5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4 };
const TYPE_WIDTH: Record<string, number> = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4, MAT4: 16 };
const MAX_COUNT = 1 << 26;

function splitGlb(bytes: Uint8Array): { json: Json; bin: Uint8Array } {
  if (bytes.byteLength < 20) throw new GltfError('shorter than a GLB header');
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (dv.getUint32(0, true) !== 0x46546c67) throw new GltfError('not a GLB file (magic)');
  if (dv.getUint32(4, true) !== 2) throw new GltfError(`GLB version ${dv.getUint32(4, true)}, expected 2`);
  if (dv.getUint32(8, true) !== bytes.byteLength) throw new GltfError('GLB length disagrees with the file');
  let at = 12;
  let json: Json = null;
  let bin: Uint8Array = new Uint8Array(0);
  while (at + 8 <= bytes.byteLength) {
    const len = dv.getUint32(at, true);
    const type = dv.getUint32(at + 4, true);
    if (at + 8 + len > bytes.byteLength) throw new GltfError('a GLB chunk runs past the end of the file');
    const chunk = bytes.subarray(at + 8, at + 8 + len);
    if (type === 0x4e4f534a) json = JSON.parse(new TextDecoder().decode(chunk));
    else if (type === 0x004e4942) bin = chunk;
    at += 8 + len;
  }
  if (!json || typeof json !== 'object') throw new GltfError('no JSON chunk');
  return { json, bin };
}

// Accessor `i` as float64-free typed data, checked against its view and the buffer.
function accessor(doc: Json, bin: Uint8Array, i: unknown, what: string): { data: Float32Array | Uint16Array | Uint32Array | Uint8Array; width: number; count: number } {
  const a = Number.isInteger(i) ? doc.accessors?.[i as number] : undefined;
  if (!a) throw new GltfError(`${what}: accessor ${String(i)} does not exist`);
  const width = TYPE_WIDTH[a.type as string];
  const cb = COMPONENT_BYTES[a.componentType as number];
  const count = a.count;
  if (!width || !cb || !Number.isInteger(count) || count < 0 || count > MAX_COUNT) throw new GltfError(`${what}: accessor ${String(i)} has a bad type or count`);
  const view = doc.bufferViews?.[a.bufferView];
  if (!view || (view.buffer ?? 0) !== 0) throw new GltfError(`${what}: accessor ${String(i)} has no buffer view in the GLB buffer`);
  const stride = view.byteStride ?? width * cb;
  const start = (view.byteOffset ?? 0) + (a.byteOffset ?? 0);
  const end = count === 0 ? start : start + stride * (count - 1) + width * cb;
  if (start < 0 || end > (view.byteOffset ?? 0) + view.byteLength || end > bin.byteLength || stride < width * cb)
    throw new GltfError(`${what}: accessor ${String(i)} runs past its buffer`);
  const out =
    a.componentType === 5126 ? new Float32Array(count * width) : a.componentType === 5125 ? new Uint32Array(count * width) : a.componentType === 5123 ? new Uint16Array(count * width) : new Uint8Array(count * width);
  const dv = new DataView(bin.buffer, bin.byteOffset, bin.byteLength);
  for (let e = 0; e < count; ++e)
    for (let c = 0; c < width; ++c) {
      const o = start + e * stride + c * cb;
      out[e * width + c] =
        a.componentType === 5126 ? dv.getFloat32(o, true) : a.componentType === 5125 ? dv.getUint32(o, true) : a.componentType === 5123 ? dv.getUint16(o, true) : dv.getUint8(o);
    }
  return { data: out, width, count };
}

function floats(doc: Json, bin: Uint8Array, i: unknown, width: number, what: string): Float32Array {
  const a = accessor(doc, bin, i, what);
  if (!(a.data instanceof Float32Array) || a.width !== width) throw new GltfError(`${what}: expected FLOAT with ${width} components`);
  return a.data;
}

const DRACO = 'KHR_draco_mesh_compression';
type Data = Float32Array | Uint16Array | Uint32Array | Uint8Array;
type Access = (i: unknown, what: string) => { data: Data; width: number; count: number };

// The payload and the attribute requests of a primitive's KHR_draco_mesh_compression, checked.
function dracoRequest(doc: Json, bin: Uint8Array, prim: Json, what: string): { bytes: Uint8Array; requests: Record<string, DracoAttributeRequest> } {
  const ext = prim.extensions[DRACO];
  const view = doc.bufferViews?.[ext?.bufferView];
  if (!view || (view.buffer ?? 0) !== 0) throw new GltfError(`${what}: the Draco buffer view does not exist`);
  const start = view.byteOffset ?? 0;
  if (!Number.isInteger(start) || !Number.isInteger(view.byteLength) || start < 0 || start + view.byteLength > bin.byteLength) throw new GltfError(`${what}: the Draco buffer view lies beyond the buffer`);
  const requests: Record<string, DracoAttributeRequest> = {};
  for (const [name, id] of Object.entries((ext.attributes ?? {}) as Record<string, unknown>)) {
    const a = doc.accessors?.[prim.attributes?.[name]];
    if (!a || !Number.isInteger(id) || (id as number) < 0 || !TYPE_WIDTH[a.type] || ![5121, 5123, 5125, 5126].includes(a.componentType)) throw new GltfError(`${what}: Draco attribute ${name} has no valid id or accessor`);
    requests[name] = { id: id as number, components: TYPE_WIDTH[a.type], componentType: a.componentType };
  }
  return { bytes: bin.subarray(start, start + view.byteLength), requests };
}

// Accessors of a Draco-compressed primitive: the decoded data, its count checked against each.
function dracoAccess(doc: Json, prim: Json, p: DecodedPrimitive): Access {
  return (i, name) => {
    const a = Number.isInteger(i) ? doc.accessors?.[i as number] : undefined;
    const key = i === prim.indices ? 'indices' : Object.keys(prim.attributes).find((k) => prim.attributes[k] === i);
    const data = key === 'indices' ? p.index : key !== undefined ? p.attributes[key] : undefined;
    if (!a || !data) throw new GltfError(`${name}: accessor ${String(i)} is not in the Draco data`);
    const width = TYPE_WIDTH[a.type as string];
    if (a.count * width !== data.length) throw new GltfError(`${name}: accessor ${String(i)} counts ${a.count}, the Draco data ${data.length / width}`);
    return { data, width, count: a.count };
  };
}

function readMesh(doc: Json, bin: Uint8Array, k: number, decoded?: DecodedPrimitive): SceneMesh {
  const m = doc.meshes[k];
  const what = `mesh ${k}`;
  const prim = m?.primitives?.[0];
  if (!prim || (prim.mode ?? 4) !== 4) throw new GltfError(`${what}: needs one TRIANGLES primitive`);
  const access: Access = decoded ? dracoAccess(doc, prim, decoded) : (i, w) => accessor(doc, bin, i, w);
  const floatsOf = (i: unknown, width: number, w: string): Float32Array => {
    const a = access(i, w);
    if (!(a.data instanceof Float32Array) || a.width !== width) throw new GltfError(`${w}: expected FLOAT with ${width} components`);
    return a.data;
  };
  const position = floatsOf(prim.attributes?.POSITION, 3, `${what} POSITION`);
  const nv = position.length / 3;
  const idx = access(prim.indices, `${what} indices`);
  const index = Uint32Array.from(idx.data);
  if (index.length % 3 !== 0) throw new GltfError(`${what}: index count is not a multiple of 3`);
  for (const v of index) if (v >= nv) throw new GltfError(`${what}: index ${v} beyond ${nv} vertices`);
  let joints: Uint16Array | null = null;
  let weights: Float32Array | null = null;
  if (prim.attributes.JOINTS_0 !== undefined) {
    const j = access(prim.attributes.JOINTS_0, `${what} JOINTS_0`);
    joints = Uint16Array.from(j.data);
    weights = floatsOf(prim.attributes.WEIGHTS_0, 4, `${what} WEIGHTS_0`);
    if (j.width !== 4 || joints.length !== 4 * nv || weights.length !== 4 * nv) throw new GltfError(`${what}: JOINTS_0/WEIGHTS_0 do not match POSITION`);
  }
  const targets = ((prim.targets ?? []) as Json[]).map((t, i) => {
    const d = floats(doc, bin, t.POSITION, 3, `${what} target ${i}`);
    if (d.length !== position.length) throw new GltfError(`${what}: target ${i} has ${d.length / 3} deltas for ${nv} vertices`);
    return d;
  });
  const defaultWeights = targets.map((_, i) => Number(m.weights?.[i] ?? 0));
  return { name: String(m.name ?? `object${k}`), position, index, joints, weights, targets, defaultWeights };
}

function readNodes(doc: Json): { nodes: SceneNode[]; order: number[] } {
  const raw = (doc.nodes ?? []) as Json[];
  const nodes: SceneNode[] = raw.map((n) => ({
    parent: -1,
    translation: n.translation ?? [0, 0, 0],
    rotation: n.rotation ?? [0, 0, 0, 1],
    scale: n.scale ?? [1, 1, 1],
    matrix: Array.isArray(n.matrix) && n.matrix.length === 16 ? n.matrix.map(Number) : null,
    mesh: Number.isInteger(n.mesh) ? n.mesh : -1,
    skin: Number.isInteger(n.skin) ? n.skin : -1,
  }));
  raw.forEach((n, i) => {
    for (const c of (n.children ?? []) as number[]) {
      if (!Number.isInteger(c) || c < 0 || c >= nodes.length || nodes[c].parent >= 0 || c === i) throw new GltfError(`node ${i}: bad child ${String(c)}`);
      nodes[c].parent = i;
    }
  });
  // Parents before children (a cycle leaves nodes out: refused).
  const order: number[] = [];
  const kids = nodes.map(() => [] as number[]);
  nodes.forEach((n, i) => (n.parent >= 0 ? kids[n.parent].push(i) : order.push(i)));
  for (let at = 0; at < order.length; ++at) order.push(...kids[order[at]]);
  if (order.length !== nodes.length) throw new GltfError('the node hierarchy has a cycle');
  return { nodes, order };
}

function readClips(doc: Json, bin: Uint8Array, nodes: SceneNode[], meshes: SceneMesh[]): SceneClip[] {
  return ((doc.animations ?? []) as Json[]).map((a, ai) => {
    let duration = 0;
    const channels: SceneChannel[] = ((a.channels ?? []) as Json[]).map((c, ci) => {
      const what = `animation ${ai} channel ${ci}`;
      const s = a.samplers?.[c.sampler];
      const node = c.target?.node;
      const path = c.target?.path as ChannelPath;
      if (!s || !Number.isInteger(node) || node < 0 || node >= nodes.length) throw new GltfError(`${what}: bad sampler or node`);
      const interpolation = (s.interpolation ?? 'LINEAR') as Interpolation;
      if (!['LINEAR', 'STEP', 'CUBICSPLINE'].includes(interpolation)) throw new GltfError(`${what}: interpolation ${String(interpolation)}`);
      const times = floats(doc, bin, s.input, 1, `${what} input`);
      const mesh = nodes[node].mesh;
      const width = path === 'rotation' ? 4 : path === 'weights' ? (mesh >= 0 && meshes[mesh] ? meshes[mesh].targets.length : 0) : 3;
      if (!['translation', 'rotation', 'scale', 'weights'].includes(path)) throw new GltfError(`${what}: path ${String(path)}`);
      const out = accessor(doc, bin, s.output, `${what} output`);
      if (!(out.data instanceof Float32Array)) throw new GltfError(`${what}: output is not FLOAT`);
      const perKey = width * (interpolation === 'CUBICSPLINE' ? 3 : 1);
      if (out.data.length !== perKey * times.length) throw new GltfError(`${what}: ${out.data.length} output values for ${times.length} keys`);
      for (let i = 1; i < times.length; ++i) if (!(times[i] > times[i - 1])) throw new GltfError(`${what}: key times not increasing`);
      if (times.length > 0) duration = Math.max(duration, times[times.length - 1]);
      return { node, path, interpolation, times, values: out.data, width };
    });
    return { name: String(a.name ?? `clip${ai}`), duration, channels };
  });
}

// Decodes a KHR_draco_mesh_compression payload (src/draco: in the Web Worker, or in Node tests).
export type DracoDecode = (bytes: Uint8Array, requests: Record<string, DracoAttributeRequest>, what: string) => Promise<DecodedPrimitive>;

// Per mesh of scene.glb its decoded Draco payload (undefined for an uncompressed mesh): what
// readSceneGlb takes as `decoded`.
export async function decodeSceneGlbDraco(bytes: Uint8Array, decode: DracoDecode): Promise<(DecodedPrimitive | undefined)[]> {
  const { json: doc, bin } = splitGlb(bytes);
  return Promise.all(
    ((doc.meshes ?? []) as Json[]).map(async (m, k) => {
      const prim = m?.primitives?.[0];
      if (!prim?.extensions?.[DRACO]) return undefined;
      const { bytes: payload, requests } = dracoRequest(doc, bin, prim, `mesh ${k}`);
      return decode(payload, requests, `scene.glb mesh ${k}`);
    }),
  );
}

export function readSceneGlb(bytes: Uint8Array, decoded: (DecodedPrimitive | undefined)[] = []): SceneGlb {
  const { json: doc, bin } = splitGlb(bytes);
  const { nodes, order } = readNodes(doc);
  const meshes = ((doc.meshes ?? []) as Json[]).map((m, k) => {
    if (m?.primitives?.[0]?.extensions?.[DRACO] && !decoded[k]) throw new GltfError(`mesh ${k}: Draco-compressed, and not decoded`);
    return readMesh(doc, bin, k, decoded[k]);
  });
  const meshNode = meshes.map((_, k) => nodes.findIndex((n) => n.mesh === k));
  meshNode.forEach((n, k) => {
    if (n < 0) throw new GltfError(`mesh ${k} is on no node`);
  });
  const skins: SceneSkin[] = ((doc.skins ?? []) as Json[]).map((s, si) => {
    const joints = ((s.joints ?? []) as number[]).map((j) => {
      if (!Number.isInteger(j) || j < 0 || j >= nodes.length) throw new GltfError(`skin ${si}: joint ${String(j)} does not exist`);
      return j;
    });
    const ibm = s.inverseBindMatrices !== undefined ? floats(doc, bin, s.inverseBindMatrices, 16, `skin ${si} inverseBindMatrices`) : null;
    if (ibm && ibm.length !== 16 * joints.length) throw new GltfError(`skin ${si}: ${ibm.length / 16} matrices for ${joints.length} joints`);
    const inverseBind = joints.map((_, j) => (ibm ? Float64Array.from(ibm.subarray(16 * j, 16 * j + 16)) : Float64Array.from([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1])));
    return { joints, inverseBind };
  });
  meshes.forEach((m, k) => {
    const skin = nodes[meshNode[k]].skin;
    if (skin >= skins.length) throw new GltfError(`node ${meshNode[k]}: skin ${skin} does not exist`);
    if (skin >= 0 && m.joints) for (const j of m.joints) if (j >= skins[skin].joints.length) throw new GltfError(`mesh ${k}: joint ${j} beyond its skin`);
  });
  const clips = readClips(doc, bin, nodes, meshes);
  return { nodes, order, meshes, meshNode, skins, clips };
}
