// Decoding of one tile file (proto/hierarchy-format.md "Tile files", version 2): the four named
// attributes and the optional colour, found by their metadata `name`; checks the reader side of
// the format (point count, levels, radius order inside the tile). Tiles carry no hierarchy index.
// Runs in the Draco Web Worker (draco/worker.ts) and in Node tests with the npm draco3d build.
import { attributeByName, DecodeError, readAttribute, readOptionalBytes, toDracoArray, type DracoModule } from '../draco/decode';

/* eslint-disable @typescript-eslint/no-explicit-any */
export interface DecodedTile {
  count: number;
  position: Float32Array; // 3 per point
  normal: Float32Array; // 3 per point
  radius: Float32Array; // non-increasing
  level: Int32Array;
  albedo?: Uint8Array;
  colour?: Uint8Array;
}

const MAX_POINTS = 1 << 20;

function required(M: DracoModule, decoder: any, pc: any, name: string, what: string): any {
  const a = attributeByName(M, decoder, pc, name);
  if (!a || !a.ptr) throw new DecodeError(`${what}: no attribute with metadata name "${name}"`);
  return a;
}

function check(t: DecodedTile, what: string): void {
  for (let i = 0; i < t.count; ++i) {
    if (!Number.isFinite(t.radius[i]) || t.radius[i] <= 0) throw new DecodeError(`${what}: point ${i} has radius ${t.radius[i]}`);
    if (i > 0 && t.radius[i] > t.radius[i - 1]) throw new DecodeError(`${what}: radii are not largest first at point ${i}`);
    if (t.level[i] < 0 || t.level[i] > 1023) throw new DecodeError(`${what}: point ${i} has level ${t.level[i]}`);
  }
  for (let i = 0; i < 3 * t.count; ++i)
    if (!Number.isFinite(t.position[i]) || !Number.isFinite(t.normal[i])) throw new DecodeError(`${what}: point ${Math.floor(i / 3)} has a non-finite position or normal`);
}

// Tile bytes → arrays. Throws DecodeError naming `what` (the tile) and the problem.
export function decodeTile(M: DracoModule, bytes: Uint8Array, what: string): DecodedTile {
  const decoder = new M.Decoder();
  const buffer = toDracoArray(M, bytes);
  let pc: any = null;
  try {
    if (decoder.GetEncodedGeometryType(buffer) !== M.POINT_CLOUD) throw new DecodeError(`${what}: not a Draco point cloud`);
    pc = new M.PointCloud();
    const status = decoder.DecodeBufferToPointCloud(buffer, pc);
    if (!status.ok() || pc.ptr === 0) throw new DecodeError(`${what}: ${status.error_msg()}`);
    const count = pc.num_points();
    if (count < 1 || count > MAX_POINTS) throw new DecodeError(`${what}: ${count} points, a tile holds 1 to ${MAX_POINTS}`);
    const read = (name: string, kind: 'float' | 'int', comps: number) => readAttribute(M, decoder, pc, required(M, decoder, pc, name, what), kind, comps, `${what} ${name}`);
    const t: DecodedTile = {
      count,
      position: read('position', 'float', 3) as Float32Array,
      normal: read('normal', 'float', 3) as Float32Array,
      radius: read('radius', 'float', 1) as Float32Array,
      level: read('level', 'int', 1) as Int32Array,
      albedo: readOptionalBytes(M, decoder, pc, 'albedo', 1, what),
      colour: readOptionalBytes(M, decoder, pc, 'colour', 3, what),
    };
    check(t, what);
    return t;
  } finally {
    if (pc) M.destroy(pc);
    M.destroy(buffer);
    M.destroy(decoder);
  }
}

// The typed arrays of a decoded tile, for a zero-copy postMessage.
export function tileTransferables(t: DecodedTile): ArrayBuffer[] {
  const out = [t.position, t.normal, t.radius, t.level].map((a) => a.buffer as ArrayBuffer);
  for (const a of [t.albedo, t.colour]) if (a) out.push(a.buffer as ArrayBuffer);
  return out;
}
