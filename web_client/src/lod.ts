// Level-of-detail selection for the stipple hierarchy (paper section 4.7, proto/shaders/README.md
// "The visible prefix"). The point array is ordered by radius, largest first, so the points worth
// drawing are a prefix: the traversal stops where even the nearest possible placement of a point
// cannot give a stipple (g > 0 in the tone function) — every later point is smaller still. The
// points are also split into spatial chunks (each keeping hierarchy order) so a chunk outside the
// view is skipped and a far chunk draws a shorter prefix than a near one.
// Pure functions only, so they are unit tested without a GPU.

export type Vec3 = readonly [number, number, number];

const HEX_CELL = Math.sqrt(3) / 2;

// Smallest projected radius (pixels) at which a point can still give a stipple:
// r_min = sqrt(a / ((√3/2) · q · T_max)), a = π D²/4, T_max = 1 with silhouettes else min(s, 1).
export function minRadiusPx(maxSize: number, fade: number, saturation: number, silhouettes: boolean): number {
  const a = (Math.PI * maxSize * maxSize) / 4;
  const tmax = silhouettes ? 1 : Math.min(Math.max(saturation, 1e-6), 1);
  return Math.sqrt(a / (HEX_CELL * Math.max(fade, 1) * tmax));
}

// Fade range q from the per-level counts (README): q = (N_0 / N_T)^(1/T) with N_L the points at
// levels >= L, clamped to [2, 8]; 4 with a single level.
export function fadeFromLevelCounts(levelCounts: readonly number[]): number {
  let top = levelCounts.length - 1;
  while (top > 0 && levelCounts[top] === 0) --top;
  if (top <= 0) return 4;
  const nTop = levelCounts[top];
  let n0 = 0;
  for (const c of levelCounts) n0 += c;
  if (nTop <= 0 || n0 <= 0) return 4;
  const q = Math.pow(n0 / nTop, 1 / top);
  return Math.min(8, Math.max(2, q));
}

// Pixels per world unit at eye depth 1 for a perspective camera: P[1][1] · H/2.
export function focalLengthPx(fovYDeg: number, viewportHeightPx: number): number {
  const half = (Math.min(Math.max(fovYDeg, 1e-3), 179.999) * Math.PI) / 360;
  return viewportHeightPx / (2 * Math.tan(half));
}

// Smallest world radius worth drawing at eye depth `depth`.
export function radiusThreshold(rMinPx: number, depth: number, focalPx: number): number {
  return (rMinPx * Math.max(depth, 0)) / Math.max(focalPx, 1e-12);
}

// Length of the prefix of radii[start, start + count) with radius >= threshold. Precondition: the
// range is non-increasing (hierarchy order); binary search, O(log count).
export function prefixLength(radii: ArrayLike<number>, threshold: number, start = 0, count = radii.length - start): number {
  let lo = 0;
  let hi = count;
  while (lo < hi) {
    const mid = (lo + hi) >>> 1;
    if (radii[start + mid] >= threshold) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

// Points of a prefix that ends at point level `level` (inclusive, 0 = finest): the sum of the
// counts of every level >= `level`, clamped to the point count.
export function prefixForLevel(levelCounts: readonly number[], level: number, total: number): number {
  let s = 0;
  for (let l = Math.max(0, Math.floor(level)); l < levelCounts.length; ++l) s += levelCounts[l];
  return Math.min(s, total);
}

export function isNonIncreasing(radii: ArrayLike<number>): boolean {
  for (let i = 1; i < radii.length; ++i) if (radii[i] > radii[i - 1]) return false;
  return true;
}

// ---- Chunks -----------------------------------------------------------------------------------

export interface Chunk {
  start: number; // first point of the chunk in the reordered arrays
  count: number;
  center: [number, number, number]; // bounding sphere of the chunk's points
  boundRadius: number;
}

export interface ChunkLayout {
  order: Uint32Array; // order[j] = original index of reordered point j
  chunks: Chunk[];
}

// Groups points into cells of a grid × grid × grid lattice over their bounding box; within a
// chunk the original (hierarchy) order is kept, so every chunk is itself radius-sorted. Empty
// cells are left out. Deterministic: chunks in cell order, points in input order.
export function buildChunks(position: ArrayLike<number>, grid = 4): ChunkLayout {
  const n = Math.floor(position.length / 3);
  const g = Math.max(1, Math.floor(grid));
  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < n; ++i)
    for (let k = 0; k < 3; ++k) {
      const v = position[3 * i + k];
      if (v < min[k]) min[k] = v;
      if (v > max[k]) max[k] = v;
    }
  const cellOf = new Uint32Array(n);
  const cells = g * g * g;
  const counts = new Uint32Array(cells + 1);
  for (let i = 0; i < n; ++i) {
    let c = 0;
    for (let k = 0; k < 3; ++k) {
      const ext = max[k] - min[k];
      const t = ext > 0 ? (position[3 * i + k] - min[k]) / ext : 0;
      c = c * g + Math.min(g - 1, Math.max(0, Math.floor(t * g)));
    }
    cellOf[i] = c;
    counts[c + 1]++;
  }
  for (let c = 0; c < cells; ++c) counts[c + 1] += counts[c];
  const cursor = counts.slice(0, cells);
  const order = new Uint32Array(n);
  for (let i = 0; i < n; ++i) order[cursor[cellOf[i]]++] = i;
  const chunks: Chunk[] = [];
  for (let c = 0; c < cells; ++c) {
    const start = counts[c];
    const count = counts[c + 1] - start;
    if (count === 0) continue;
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    for (let j = start; j < start + count; ++j)
      for (let k = 0; k < 3; ++k) {
        const v = position[3 * order[j] + k];
        if (v < lo[k]) lo[k] = v;
        if (v > hi[k]) hi[k] = v;
      }
    const center: [number, number, number] = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
    let r2 = 0;
    for (let j = start; j < start + count; ++j) {
      const i = order[j];
      const dx = position[3 * i] - center[0];
      const dy = position[3 * i + 1] - center[1];
      const dz = position[3 * i + 2] - center[2];
      r2 = Math.max(r2, dx * dx + dy * dy + dz * dz);
    }
    chunks.push({ start, count, center, boundRadius: Math.sqrt(r2) });
  }
  return { order, chunks };
}

export interface LodView {
  eye: Vec3;
  focalPx: number; // P[1][1] · H/2
  near: number; // near plane distance
  // Optional visibility test of a bounding sphere (the view frustum); absent = all visible.
  sphereVisible?: (center: Vec3, radius: number) => boolean;
}

export interface DrawRange {
  start: number;
  count: number;
}

// The ranges to draw: for each visible chunk, its prefix down to the radius that can still give a
// stipple at the chunk's nearest possible eye distance (|centre − e| − bound radius, >= near).
export function selectRanges(layout: ChunkLayout, radii: ArrayLike<number>, view: LodView, rMinPx: number): DrawRange[] {
  const out: DrawRange[] = [];
  for (const ch of layout.chunks) {
    if (view.sphereVisible && !view.sphereVisible(ch.center, ch.boundRadius)) continue;
    const dx = ch.center[0] - view.eye[0];
    const dy = ch.center[1] - view.eye[1];
    const dz = ch.center[2] - view.eye[2];
    const depth = Math.max(Math.sqrt(dx * dx + dy * dy + dz * dz) - ch.boundRadius, view.near);
    const count = prefixLength(radii, radiusThreshold(rMinPx, depth, view.focalPx), ch.start, ch.count);
    if (count > 0) out.push({ start: ch.start, count });
  }
  return out;
}

export function totalCount(ranges: readonly DrawRange[]): number {
  let s = 0;
  for (const r of ranges) s += r.count;
  return s;
}
