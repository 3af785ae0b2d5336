// Finer levels on demand in the browser (issue 13): the server's refinement blocks
// (proto/hierarchy-format.md "Refinement blocks", GET /v1/jobs/{id}/refine/...), chosen by the
// rule `stipple render` uses (proto/hierarchy-format.md "Finer levels on demand": a level-k box is
// wanted when a point of radius rho_k in it can be in the frustum and larger than r_min), coarse
// first and nearest first, under what the tiles leave of the point budget, cancelled when the view
// no longer wants them, retried after the server's Retry-After when it is busy. A block is drawn
// only while its parent block is resident, so each region shows a prefix of the levels.
import type { TileView } from './selection';
import { boxDistance, type Vec3 } from './tile_index';

export interface RefineLevel {
  level: number;
  radius: number;
  blockDepth: number;
}

export interface RefineIndex {
  origin: Vec3;
  side: number;
  levels: RefineLevel[];
  level1: [number, number, number][];
}

// index.json → RefineIndex; throws on anything malformed.
export function parseRefineIndex(j: unknown): RefineIndex {
  const o = j as { format?: string; origin?: number[]; side?: number; levels?: { level: number; radius: number; block_depth: number }[]; level1_blocks?: number[][] };
  const num = (x: unknown) => typeof x === 'number' && Number.isFinite(x);
  if (o?.format !== 'stipple-refinement' || !Array.isArray(o.origin) || o.origin.length !== 3 || !o.origin.every(num) || !num(o.side) || !(o.side! > 0)) throw new Error('refine/index.json: not a refinement index');
  const levels = (o.levels ?? []).map((l, i) => {
    if (l.level !== i + 1 || !num(l.radius) || !(l.radius > 0) || !Number.isInteger(l.block_depth) || l.block_depth < 0 || l.block_depth > 30) throw new Error(`refine/index.json: level ${i + 1} is malformed`);
    return { level: l.level, radius: l.radius, blockDepth: l.block_depth };
  });
  const n = levels.length ? 2 ** levels[0].blockDepth : 0;
  const level1 = (o.level1_blocks ?? []).map((b) => {
    if (!Array.isArray(b) || b.length !== 3 || !b.every((c) => Number.isInteger(c) && c >= 0 && c < n)) throw new Error('refine/index.json: a level-1 block is malformed');
    return [b[0], b[1], b[2]] as [number, number, number];
  });
  return { origin: o.origin as unknown as Vec3, side: o.side!, levels, level1 };
}

export interface Block {
  id: string; // "k-x-y-z"
  level: number;
  xyz: [number, number, number];
  lo: Vec3;
  hi: Vec3;
  parent: string | null;
}

export function makeBlock(ix: RefineIndex, level: number, xyz: [number, number, number]): Block {
  const d = ix.levels[level - 1].blockDepth;
  const s = ix.side / 2 ** d;
  const lo = [0, 1, 2].map((a) => ix.origin[a] + xyz[a] * s) as Vec3;
  const hi = lo.map((v) => v + s) as Vec3;
  let parent: string | null = null;
  if (level > 1) {
    const sh = d - ix.levels[level - 2].blockDepth;
    parent = `${level - 1}-${xyz[0] >> sh}-${xyz[1] >> sh}-${xyz[2] >> sh}`;
  }
  return { id: `${level}-${xyz[0]}-${xyz[1]}-${xyz[2]}`, level, xyz, lo, hi, parent };
}

// The children of `b` at the next level that hold surface: a child is kept when one of the
// block's points lies in its box grown by 2 rho_k (k = b's level).
export function childBlocks(ix: RefineIndex, b: Block, position: ArrayLike<number>): Block[] {
  if (b.level >= ix.levels.length) return [];
  const sh = ix.levels[b.level].blockDepth - ix.levels[b.level - 1].blockDepth;
  const g = 2 * ix.levels[b.level - 1].radius;
  const out: Block[] = [];
  const n = sh ? 8 : 1;
  for (let i = 0; i < n; ++i) {
    const xyz: [number, number, number] = sh ? [2 * b.xyz[0] + (i >> 2), 2 * b.xyz[1] + ((i >> 1) & 1), 2 * b.xyz[2] + (i & 1)] : [...b.xyz];
    const c = makeBlock(ix, b.level + 1, xyz);
    for (let p = 0; p < position.length; p += 3) {
      let inside = true;
      for (let a = 0; a < 3 && inside; ++a) inside = position[p + a] >= c.lo[a] - g && position[p + a] <= c.hi[a] + g;
      if (inside) {
        out.push(c);
        break;
      }
    }
  }
  return out;
}

// The selection rule of `stipple render` (preview/view_refinement.cpp refinement_wanted) on a
// block box at radius R: null when not wanted, else its nearest depth for ordering and drawing.
export function blockWanted(b: Block, R: number, view: TileView, marginPx = 32): number | null {
  const c = [0, 1, 2].map((a) => (b.lo[a] + b.hi[a]) / 2);
  const half = (b.hi[0] - b.lo[0]) / 2;
  const reach = Math.sqrt(3) * half + R;
  const vp = view.viewProjection;
  // Eye depth of the centre: clip w of a perspective projection (column-major: row 3).
  const depth = vp && vp.length === 16 ? vp[3] * c[0] + vp[7] * c[1] + vp[11] * c[2] + vp[15] : boxDistance(view.eye, b.lo, b.hi, 0) + reach;
  if (depth + reach < view.near) return null;
  const w = Math.max(depth - reach, view.near);
  if ((R * view.focalPx) / w <= view.rMinPx) return null;
  const m = reach + (marginPx * Math.max(depth + reach, w)) / view.focalPx;
  if (view.boxVisible && !view.boxVisible(c.map((v) => v - m) as Vec3, c.map((v) => v + m) as Vec3)) return null;
  return w;
}
