// Decoding of hierarchy.drc and mesh.drc (proto/hierarchy-format.md) with a Draco decoder module
// (the Emscripten `DracoDecoderModule`: three's browser build in the Web Worker, the npm draco3d
// build in Node tests — the same code runs in both). Attributes are found by their metadata
// `name`, never by position, so the files may add attributes later.

/* eslint-disable @typescript-eslint/no-explicit-any */
export type DracoModule = any;

export interface DecodedHierarchy {
  count: number;
  position: Float32Array; // 3 per point
  normal: Float32Array; // 3 per point
  radius: Float32Array;
  level: Int32Array;
  face: Int32Array;
  uv: Float32Array; // 2 per point
  albedo?: Uint8Array; // optional (issue 11): linear luminance x 255 per point
  colour?: Uint8Array; // optional: sRGB colour, 3 per point
  metadata: Metadata; // geometry metadata (proto/hierarchy-format.md), typed by key
  levelCounts: number[]; // levelCounts[l] = points with level l (from metadata, else counted)
  bboxMin: [number, number, number];
  bboxMax: [number, number, number];
  sorted: boolean; // radius non-increasing (what the prefix LOD needs)
}

export interface DecodedMesh {
  position: Float32Array; // 3 per vertex
  index: Uint32Array; // 3 per triangle, in input face order
}

export class DecodeError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'DecodeError';
  }
}

const HIERARCHY_ATTRIBUTES = ['radius', 'level', 'face', 'uv'] as const;

export function toDracoArray(M: DracoModule, bytes: Uint8Array): any {
  const buffer = new M.DecoderBuffer();
  buffer.Init(new Int8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength), bytes.byteLength);
  return buffer;
}

export function readAttribute(
  M: DracoModule,
  decoder: any,
  geometry: any,
  attr: any,
  kind: 'float' | 'int',
  expectComponents: number,
  what: string,
): Float32Array | Int32Array {
  const comps = attr.num_components();
  if (comps !== expectComponents)
    throw new DecodeError(`${what}: attribute has ${comps} components, expected ${expectComponents}`);
  const n = geometry.num_points() * comps;
  const bytes = n * 4;
  const ptr = M._malloc(bytes);
  try {
    const type = kind === 'float' ? M.DT_FLOAT32 : M.DT_INT32;
    const ok = decoder.GetAttributeDataArrayForAllPoints(geometry, attr, type, bytes, ptr);
    if (!ok) throw new DecodeError(`${what}: cannot read attribute values`);
    const heap = kind === 'float' ? M.HEAPF32 : M.HEAP32;
    const view = heap.subarray(ptr / 4, ptr / 4 + n);
    return kind === 'float' ? new Float32Array(view) : new Int32Array(view);
  } finally {
    M._free(ptr);
  }
}

// The optional uint8 attribute `name` (proto/hierarchy-format.md), or undefined.
export function readOptionalBytes(M: DracoModule, decoder: any, pc: any, name: string, comps: number, what: string): Uint8Array | undefined {
  const a = attributeByName(M, decoder, pc, name);
  if (!a || !a.ptr) return undefined;
  if (a.num_components() !== comps) throw new DecodeError(`${what}: attribute "${name}" has ${a.num_components()} components, expected ${comps}`);
  const n = pc.num_points() * comps;
  const ptr = M._malloc(n);
  try {
    if (!decoder.GetAttributeDataArrayForAllPoints(pc, a, M.DT_UINT8, n, ptr)) throw new DecodeError(`${what}: cannot read attribute "${name}"`);
    return new Uint8Array(M.HEAPU8.subarray(ptr, ptr + n));
  } finally {
    M._free(ptr);
  }
}

export function attributeByName(_M: DracoModule, decoder: any, pc: any, name: string): any | null {
  const id = decoder.GetAttributeIdByMetadataEntry(pc, 'name', name);
  if (id < 0) return null;
  return decoder.GetAttribute(pc, id);
}

// Geometry metadata keys of proto/hierarchy-format.md by Draco entry type (entries carry no type
// tag, so a reader must know it); unknown keys are skipped.
const STRING_KEYS = ['format', 'options_json', 'seed'];
const INT_KEYS = ['version', 'point_count', 'lossless'];
const DOUBLE_KEYS = ['surface_area', 'bbox_min_x', 'bbox_min_y', 'bbox_min_z', 'bbox_max_x', 'bbox_max_y', 'bbox_max_z'];
const INT_ARRAY_KEYS = ['level_counts'];

export type Metadata = Record<string, string | number | number[]>;

function readMetadata(M: DracoModule, decoder: any, pc: any): Metadata {
  const out: Metadata = {};
  const md = decoder.GetMetadata(pc);
  if (!md || !md.ptr) return out;
  const q = new M.MetadataQuerier();
  try {
    for (const k of STRING_KEYS) if (q.HasEntry(md, k)) out[k] = q.GetStringEntry(md, k);
    for (const k of INT_KEYS) if (q.HasEntry(md, k)) out[k] = q.GetIntEntry(md, k);
    for (const k of DOUBLE_KEYS) if (q.HasEntry(md, k)) out[k] = q.GetDoubleEntry(md, k);
    for (const k of INT_ARRAY_KEYS)
      if (q.HasEntry(md, k)) {
        const a = new M.DracoInt32Array();
        try {
          q.GetIntEntryArray(md, k, a);
          const n = a.size();
          const v: number[] = [];
          for (let i = 0; i < n; ++i) v.push(a.GetValue(i));
          out[k] = v;
        } finally {
          M.destroy(a);
        }
      }
  } finally {
    M.destroy(q);
  }
  return out;
}

function bboxOf(pos: Float32Array): { min: [number, number, number]; max: [number, number, number] } {
  const min: [number, number, number] = [Infinity, Infinity, Infinity];
  const max: [number, number, number] = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < pos.length; i += 3) {
    for (let k = 0; k < 3; ++k) {
      const v = pos[i + k];
      if (v < min[k]) min[k] = v;
      if (v > max[k]) max[k] = v;
    }
  }
  if (pos.length === 0) return { min: [0, 0, 0], max: [0, 0, 0] };
  return { min, max };
}

// hierarchy.drc bytes → arrays. Throws DecodeError naming `what` (the file) and the problem.
export function decodeHierarchy(M: DracoModule, bytes: Uint8Array, what = 'hierarchy.drc'): DecodedHierarchy {
  const decoder = new M.Decoder();
  const buffer = toDracoArray(M, bytes);
  let pc: any = null;
  try {
    const type = decoder.GetEncodedGeometryType(buffer);
    if (type !== M.POINT_CLOUD) throw new DecodeError(`${what}: not a Draco point cloud`);
    pc = new M.PointCloud();
    const status = decoder.DecodeBufferToPointCloud(buffer, pc);
    if (!status.ok() || pc.ptr === 0) throw new DecodeError(`${what}: ${status.error_msg()}`);
    const count = pc.num_points();
    const posAttr = attributeByName(M, decoder, pc, 'position') ?? decoder.GetAttribute(pc, decoder.GetAttributeId(pc, M.POSITION));
    const nrmAttr = attributeByName(M, decoder, pc, 'normal') ?? decoder.GetAttribute(pc, decoder.GetAttributeId(pc, M.NORMAL));
    if (!posAttr || !posAttr.ptr) throw new DecodeError(`${what}: no POSITION attribute`);
    if (!nrmAttr || !nrmAttr.ptr) throw new DecodeError(`${what}: no NORMAL attribute`);
    const attrs: Record<string, any> = {};
    for (const name of HIERARCHY_ATTRIBUTES) {
      const a = attributeByName(M, decoder, pc, name);
      if (!a || !a.ptr) throw new DecodeError(`${what}: no attribute with metadata name "${name}"`);
      attrs[name] = a;
    }
    const position = readAttribute(M, decoder, pc, posAttr, 'float', 3, `${what} position`) as Float32Array;
    const normal = readAttribute(M, decoder, pc, nrmAttr, 'float', 3, `${what} normal`) as Float32Array;
    const radius = readAttribute(M, decoder, pc, attrs.radius, 'float', 1, `${what} radius`) as Float32Array;
    const level = readAttribute(M, decoder, pc, attrs.level, 'int', 1, `${what} level`) as Int32Array;
    const face = readAttribute(M, decoder, pc, attrs.face, 'int', 1, `${what} face`) as Int32Array;
    const uv = readAttribute(M, decoder, pc, attrs.uv, 'float', 2, `${what} uv`) as Float32Array;
    const metadata = readMetadata(M, decoder, pc);

    let sorted = true;
    let maxLevel = -1;
    for (let i = 0; i < count; ++i) {
      if (i > 0 && radius[i] > radius[i - 1]) sorted = false;
      if (level[i] < 0) throw new DecodeError(`${what}: point ${i} has negative level ${level[i]}`);
      if (level[i] > maxLevel) maxLevel = level[i];
    }
    if (maxLevel > 4096) throw new DecodeError(`${what}: level ${maxLevel} is implausible`);
    // Count the levels ourselves: it is cheap and a file's metadata is never trusted.
    const levelCounts = new Array<number>(maxLevel + 1).fill(0);
    for (let i = 0; i < count; ++i) levelCounts[level[i]]++;
    const metaCounts = metadata.level_counts;
    if (Array.isArray(metaCounts) && (metaCounts.length !== levelCounts.length || metaCounts.some((c, l) => c !== levelCounts[l])))
      throw new DecodeError(`${what}: level_counts metadata disagrees with the levels of the points`);
    if (typeof metadata.point_count === 'number' && metadata.point_count !== count)
      throw new DecodeError(`${what}: point_count metadata says ${metadata.point_count}, the file has ${count} points`);
    const bb = bboxOf(position);
    const albedo = readOptionalBytes(M, decoder, pc, 'albedo', 1, what);
    const colour = readOptionalBytes(M, decoder, pc, 'colour', 3, what);
    return { count, position, normal, radius, level, face, uv, albedo, colour, metadata, levelCounts, bboxMin: bb.min, bboxMax: bb.max, sorted };
  } finally {
    if (pc) M.destroy(pc);
    M.destroy(buffer);
    M.destroy(decoder);
  }
}

// mesh.drc bytes → positions and triangles (face order kept by the encoder).
export function decodeMesh(M: DracoModule, bytes: Uint8Array, what = 'mesh.drc'): DecodedMesh {
  const decoder = new M.Decoder();
  const buffer = toDracoArray(M, bytes);
  let mesh: any = null;
  try {
    const type = decoder.GetEncodedGeometryType(buffer);
    if (type !== M.TRIANGULAR_MESH) throw new DecodeError(`${what}: not a Draco triangle mesh`);
    mesh = new M.Mesh();
    const status = decoder.DecodeBufferToMesh(buffer, mesh);
    if (!status.ok() || mesh.ptr === 0) throw new DecodeError(`${what}: ${status.error_msg()}`);
    const posAttr = decoder.GetAttribute(mesh, decoder.GetAttributeId(mesh, M.POSITION));
    if (!posAttr || !posAttr.ptr) throw new DecodeError(`${what}: no POSITION attribute`);
    const position = readAttribute(M, decoder, mesh, posAttr, 'float', 3, `${what} position`) as Float32Array;
    const n = mesh.num_faces() * 3;
    const bytesLen = n * 4;
    const ptr = M._malloc(bytesLen);
    let index: Uint32Array;
    try {
      decoder.GetTrianglesUInt32Array(mesh, bytesLen, ptr);
      index = new Uint32Array(M.HEAPU32.subarray(ptr / 4, ptr / 4 + n));
    } finally {
      M._free(ptr);
    }
    const nv = position.length / 3;
    for (let i = 0; i < n; ++i)
      if (index[i] >= nv) throw new DecodeError(`${what}: triangle corner ${i} refers to vertex ${index[i]} of ${nv}`);
    return { position, index };
  } finally {
    if (mesh) M.destroy(mesh);
    M.destroy(buffer);
    M.destroy(decoder);
  }
}
