// Spatial chunks inside a streamed tile (issue 13, frame time at depth): a tile holds up to 8,192
// points of one level spread over its whole kd region, so a per-tile cut draws far, off-screen
// and back-facing points whenever any part of the tile is near the eye. A decoded tile is
// regrouped into kd chunks of at most CHUNK_POINTS points (hierarchy order, radius largest
// first, kept inside each chunk) with a box, a normal cone and the largest radius per chunk; a
// frame then draws per chunk what can give ink there (proto/hierarchy-format.md "Tiles: drawing
// inside a tile"). Only points that cannot give a stipple are left out, so the picture is the
// same. Pure functions, unit tested without a GPU.
import { prefixLength, radiusThreshold } from '../lod';
import type { DecodedTile } from './decode_tile';
import { boxDistance, type Vec3 } from './tile_index';

export const CHUNK_POINTS = 128;
// Per chunk in TileChunks.data: box lo xyz, hi xyz, normal-cone axis xyz, cos of its half angle.
export const CHUNK_STRIDE = 10;

export interface TileChunks {
  start: Uint32Array;
  count: Uint32Array;
  data: Float32Array; // CHUNK_STRIDE per chunk
}

export interface ChunkedTile extends DecodedTile {
  chunks: TileChunks;
}

// The kd leaves of idx[lo, hi): split at the median of the longest box axis (ties by index)
// until a leaf has at most maxPoints; leaves in kd order. Deterministic.
function kdLeaves(pos: Float32Array, idx: Uint32Array, maxPoints: number): [number, number][] {
  const leaves: [number, number][] = [];
  const stack: [number, number][] = [[0, idx.length]];
  while (stack.length) {
    const [lo, hi] = stack.pop()!;
    if (hi - lo <= maxPoints) {
      leaves.push([lo, hi]);
      continue;
    }
    const mn = [Infinity, Infinity, Infinity];
    const mx = [-Infinity, -Infinity, -Infinity];
    for (let j = lo; j < hi; ++j)
      for (let k = 0; k < 3; ++k) {
        const v = pos[3 * idx[j] + k];
        if (v < mn[k]) mn[k] = v;
        if (v > mx[k]) mx[k] = v;
      }
    const ext = [mx[0] - mn[0], mx[1] - mn[1], mx[2] - mn[2]];
    const axis = ext[0] >= ext[1] && ext[0] >= ext[2] ? 0 : ext[1] >= ext[2] ? 1 : 2;
    idx.subarray(lo, hi).sort((a, b) => pos[3 * a + axis] - pos[3 * b + axis] || a - b);
    const mid = (lo + hi) >>> 1;
    stack.push([mid, hi], [lo, mid]); // lower half popped first: leaves in kd order
  }
  return leaves;
}

function gather<T extends Float32Array | Int32Array | Uint8Array>(a: T, order: Uint32Array, comps: number): T {
  const out = new (a.constructor as new (n: number) => T)(order.length * comps);
  for (let j = 0; j < order.length; ++j) for (let k = 0; k < comps; ++k) out[comps * j + k] = a[comps * order[j] + k];
  return out;
}

// Box and normal cone of the points [s, s + n) of an already reordered tile.
function chunkBounds(pos: Float32Array, nrm: Float32Array, s: number, n: number, out: Float32Array, o: number): void {
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  const sum = [0, 0, 0];
  const unit = (j: number, k: number) => nrm[3 * j + k] / (Math.hypot(nrm[3 * j], nrm[3 * j + 1], nrm[3 * j + 2]) || 1);
  for (let j = s; j < s + n; ++j)
    for (let k = 0; k < 3; ++k) {
      const v = pos[3 * j + k];
      lo[k] = Math.min(lo[k], v);
      hi[k] = Math.max(hi[k], v);
      sum[k] += unit(j, k);
    }
  const len = Math.hypot(sum[0], sum[1], sum[2]);
  const axis = len > 1e-6 ? sum.map((v) => v / len) : [0, 0, 0];
  let cosHalf = len > 1e-6 ? 1 : -1;
  for (let j = s; j < s + n && cosHalf > -1; ++j) cosHalf = Math.min(cosHalf, unit(j, 0) * axis[0] + unit(j, 1) * axis[1] + unit(j, 2) * axis[2]);
  out.set([lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], axis[0], axis[1], axis[2], Math.max(-1, cosHalf - 1e-4)], o);
}

// The tile regrouped into kd chunks (each in hierarchy order) with their bounds.
export function chunkTile(t: DecodedTile, maxPoints = CHUNK_POINTS): ChunkedTile {
  const idx = new Uint32Array(t.count);
  for (let i = 0; i < t.count; ++i) idx[i] = i;
  const leaves = kdLeaves(t.position, idx, Math.max(1, maxPoints));
  for (const [lo, hi] of leaves) idx.subarray(lo, hi).sort();
  const out: ChunkedTile = {
    count: t.count,
    position: gather(t.position, idx, 3),
    normal: gather(t.normal, idx, 3),
    radius: gather(t.radius, idx, 1),
    level: gather(t.level, idx, 1),
    albedo: t.albedo && gather(t.albedo, idx, 1),
    colour: t.colour && gather(t.colour, idx, 3),
    chunks: { start: new Uint32Array(leaves.length), count: new Uint32Array(leaves.length), data: new Float32Array(CHUNK_STRIDE * leaves.length) },
  };
  leaves.forEach(([lo, hi], c) => {
    out.chunks.start[c] = lo;
    out.chunks.count[c] = hi - lo;
    chunkBounds(out.position, out.normal, lo, hi - lo, out.chunks.data, CHUNK_STRIDE * c);
  });
  return out;
}

// True when every point of the chunk faces away from the eye (dot(n, e − p) < 0 for every
// normal n in the cone and every p in the box): max over the cone of n·(e − c) plus the box's
// half diagonal is negative.
export function chunkBackFacing(d: Float32Array, o: number, eye: Vec3): boolean {
  const cosA = d[o + 9];
  if (cosA <= -1) return false;
  const c = [0.5 * (d[o] + d[o + 3]), 0.5 * (d[o + 1] + d[o + 4]), 0.5 * (d[o + 2] + d[o + 5])];
  const R = 1.001 * 0.5 * Math.hypot(d[o + 3] - d[o], d[o + 4] - d[o + 1], d[o + 5] - d[o + 2]);
  const v = [eye[0] - c[0], eye[1] - c[1], eye[2] - c[2]];
  const L = Math.hypot(v[0], v[1], v[2]);
  if (L <= R) return false;
  const cosT = (v[0] * d[o + 6] + v[1] * d[o + 7] + v[2] * d[o + 8]) / L;
  if (cosT >= cosA) return false; // the eye direction lies inside the cone
  const sinT = Math.sqrt(Math.max(0, 1 - cosT * cosT));
  const sinA = Math.sqrt(Math.max(0, 1 - cosA * cosA));
  return L * (cosT * cosA + sinT * sinA) + R < 0;
}

export interface ChunkView {
  eye: Vec3;
  focalPx: number;
  near: number;
  rMinPx: number;
  // Frustum widened by the largest stipple's half size in pixels; absent = everything visible.
  chunkVisible?: (lo: Vec3, hi: Vec3) => boolean;
  cullBack?: boolean; // the opaque layer: back-facing points draw nothing
}

// Why points of a tile's old per-tile prefix are not drawn (the last frame, summed over tiles).
export interface CullCounts {
  tilePrefix: number; // the per-tile prefix (what a frame drew before the chunks)
  drawn: number;
  frustum: number; // in chunks outside the widened frustum
  backFacing: number; // in chunks facing away (opaque layer)
  small: number; // below the radius that can give a stipple at the chunk's nearest depth
}

export const noCull = (): CullCounts => ({ tilePrefix: 0, drawn: 0, frustum: 0, backFacing: 0, small: 0 });

// The ranges [start, count, start, count, ...] of a resident tile to draw, adjacent ranges merged;
// adds to `cull` what the tile's prefix at `tileThreshold` had and where it went.
export function chunkDrawRanges(c: TileChunks, radius: Float32Array, tileThreshold: number, view: ChunkView, cull: CullCounts): number[] {
  const out: number[] = [];
  const d = c.data;
  for (let k = 0; k < c.start.length; ++k) {
    const s = c.start[k];
    const prefix = prefixLength(radius, tileThreshold, s, c.count[k]);
    if (prefix === 0) continue;
    cull.tilePrefix += prefix;
    const o = CHUNK_STRIDE * k;
    const g = radius[s];
    const lo: Vec3 = [d[o] - g, d[o + 1] - g, d[o + 2] - g];
    const hi: Vec3 = [d[o + 3] + g, d[o + 4] + g, d[o + 5] + g];
    if (view.chunkVisible && !view.chunkVisible(lo, hi)) {
      cull.frustum += prefix;
      continue;
    }
    if (view.cullBack && chunkBackFacing(d, o, view.eye)) {
      cull.backFacing += prefix;
      continue;
    }
    const depth = Math.max(boxDistance(view.eye, lo, hi, 0), view.near);
    const n = prefixLength(radius, Math.max(tileThreshold, radiusThreshold(view.rMinPx, depth, view.focalPx)), s, prefix);
    cull.small += prefix - n;
    cull.drawn += n;
    if (n === 0) continue;
    const last = out.length - 2;
    if (last >= 0 && out[last] + out[last + 1] === s) out[last + 1] += n;
    else out.push(s, n);
  }
  return out;
}
