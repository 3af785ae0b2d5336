// Decoding of a glTF primitive's KHR_draco_mesh_compression payload (scene.glb, proto/scene-format.md)
// with the Draco decoder module (three's browser build in the Web Worker, npm draco3d in Node
// tests). Attributes are taken by the unique ids the extension names; every count is checked by
// the caller against the primitive's accessors (src/scene/gltf.ts), never trusted.
import { DecodeError, toDracoArray, type DracoModule } from './decode';

export type GltfComponentType = 5121 | 5123 | 5125 | 5126; // UNSIGNED_BYTE / SHORT / INT, FLOAT

export interface DracoAttributeRequest {
  id: number; // the Draco unique id from the extension's `attributes`
  components: number; // of the accessor's type
  componentType: GltfComponentType; // of the accessor
}

export interface DecodedPrimitive {
  vertexCount: number;
  index: Uint32Array; // 3 per triangle, in the payload's order
  attributes: Record<string, Float32Array | Uint16Array | Uint32Array | Uint8Array>;
}

/* eslint-disable @typescript-eslint/no-explicit-any */
function readValues(M: DracoModule, decoder: any, mesh: any, attr: any, req: DracoAttributeRequest, what: string) {
  const comps = attr.num_components();
  if (comps !== req.components) throw new DecodeError(`${what}: ${comps} components, its accessor ${req.components}`);
  const n = mesh.num_points() * comps;
  const spec =
    req.componentType === 5126
      ? { type: M.DT_FLOAT32, bytes: 4, make: (p: number) => new Float32Array(M.HEAPF32.subarray(p / 4, p / 4 + n)) }
      : req.componentType === 5125
        ? { type: M.DT_UINT32, bytes: 4, make: (p: number) => new Uint32Array(M.HEAPU32.subarray(p / 4, p / 4 + n)) }
        : req.componentType === 5123
          ? { type: M.DT_UINT16, bytes: 2, make: (p: number) => new Uint16Array(M.HEAPU16.subarray(p / 2, p / 2 + n)) }
          : { type: M.DT_UINT8, bytes: 1, make: (p: number) => new Uint8Array(M.HEAPU8.subarray(p, p + n)) };
  const ptr = M._malloc(n * spec.bytes);
  try {
    if (!decoder.GetAttributeDataArrayForAllPoints(mesh, attr, spec.type, n * spec.bytes, ptr)) throw new DecodeError(`${what}: cannot read its values`);
    return spec.make(ptr);
  } finally {
    M._free(ptr);
  }
}

// The payload `bytes` decoded: triangles and the requested attributes (name -> request).
export function decodeGltfPrimitive(M: DracoModule, bytes: Uint8Array, requests: Record<string, DracoAttributeRequest>, what: string): DecodedPrimitive {
  const decoder = new M.Decoder();
  const buffer = toDracoArray(M, bytes);
  let mesh: any = null;
  try {
    if (decoder.GetEncodedGeometryType(buffer) !== M.TRIANGULAR_MESH) throw new DecodeError(`${what}: the Draco data is not a triangle mesh`);
    mesh = new M.Mesh();
    const status = decoder.DecodeBufferToMesh(buffer, mesh);
    if (!status.ok() || mesh.ptr === 0) throw new DecodeError(`${what}: ${status.error_msg()}`);
    const vertexCount = mesh.num_points();
    const attributes: DecodedPrimitive['attributes'] = {};
    for (const [name, req] of Object.entries(requests)) {
      const attr = decoder.GetAttributeByUniqueId(mesh, req.id);
      if (!attr || !attr.ptr) throw new DecodeError(`${what}: Draco attribute ${name} (id ${req.id}) is not in the Draco data`);
      attributes[name] = readValues(M, decoder, mesh, attr, req, `${what}: Draco attribute ${name}`);
    }
    const n = mesh.num_faces() * 3;
    const ptr = M._malloc(n * 4);
    let index: Uint32Array;
    try {
      decoder.GetTrianglesUInt32Array(mesh, n * 4, ptr);
      index = new Uint32Array(M.HEAPU32.subarray(ptr / 4, ptr / 4 + n));
    } finally {
      M._free(ptr);
    }
    return { vertexCount, index, attributes };
  } finally {
    if (mesh) M.destroy(mesh);
    M.destroy(buffer);
    M.destroy(decoder);
  }
}
