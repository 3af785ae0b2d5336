// The tile selection rule (proto/hierarchy-format.md "Tiles: selection"): which tiles a view
// needs, in which order to fetch them, and how far into each a frame draws. Pure, unit tested.
import { prefixLength, radiusThreshold } from '../lod';
import { boxDistance, type DepsOf, type TileIndex, type Vec3 } from './tile_index';

export interface TileView {
  eye: Vec3;
  focalPx: number; // P[1][1] · H/2
  near: number;
  rMinPx: number; // lod.minRadiusPx: the smallest projected radius that can still give a stipple
  // Frustum test of an axis-aligned box; absent = everything visible.
  boxVisible?: (lo: Vec3, hi: Vec3) => boolean;
  viewProjection?: ArrayLike<number>; // column-major, kept for tests and tools (not used here)
  // Inside a resident tile (chunks.ts): the frustum widened by the largest stipple's half size in
  // pixels, and whether back-facing points draw nothing (the opaque layer).
  chunkVisible?: (lo: Vec3, hi: Vec3) => boolean;
  cullBack?: boolean;
}

export interface TileNeed {
  tile: number; // index into TileIndex.tiles
  depth: number; // nearest eye distance of its grown bbox (>= near)
  threshold: number; // the smallest world radius worth drawing there
}

// The tile's nearest depth and radius threshold for this view, or null when it is outside the
// view (its bbox grown by its largest radius misses the frustum) or not needed at this distance (its largest
// radius is below the threshold: it is too fine, no point of it can give a stipple here).
export function tileNeed(index: TileIndex, i: number, view: TileView): TileNeed | null {
  const t = index.tiles[i];
  const g = t.radius[1];
  if (view.boxVisible) {
    const lo: Vec3 = [t.bboxMin[0] - g, t.bboxMin[1] - g, t.bboxMin[2] - g];
    const hi: Vec3 = [t.bboxMax[0] + g, t.bboxMax[1] + g, t.bboxMax[2] + g];
    if (!view.boxVisible(lo, hi)) return null;
  }
  const depth = Math.max(boxDistance(view.eye, t.bboxMin, t.bboxMax, g), view.near);
  const threshold = radiusThreshold(view.rMinPx, depth, view.focalPx);
  if (!t.root && t.radius[1] < threshold) return null;
  return { tile: i, depth, threshold };
}

// The tiles this view wants resident, best first: the root, then by level (coarse first), then
// nearest first; closed under dependencies (a wanted tile's coarser covering tiles are wanted,
// even outside the view) and cut at `budget` points: a tile that does not fit is left out with
// every tile depending on it, so the wanted set is always drawable whole.
export function selectTiles(index: TileIndex, depsIn: readonly number[][] | DepsOf, view: TileView, budget: number): TileNeed[] {
  const deps = typeof depsIn === 'function' ? depsIn : (i: number) => depsIn[i];
  const needs = new Map<number, TileNeed>();
  for (let i = 0; i < index.tiles.length; ++i) {
    const n = tileNeed(index, i, view);
    if (n) needs.set(i, n);
  }
  // Closure: dependencies outside the view still have to be there (they are never drawn then).
  const add = (j: number) => {
    if (needs.has(j)) return;
    const t = index.tiles[j];
    const depth = Math.max(boxDistance(view.eye, t.bboxMin, t.bboxMax, t.radius[1]), view.near);
    needs.set(j, { tile: j, depth, threshold: Infinity });
  };
  for (const i of [...needs.keys()]) for (const j of deps(i)) add(j);
  if (!needs.has(0)) add(0);
  const order = [...needs.values()].sort((a, b) => {
    const ta = index.tiles[a.tile];
    const tb = index.tiles[b.tile];
    if (ta.root !== tb.root) return ta.root ? -1 : 1;
    if (ta.levels[0] !== tb.levels[0]) return tb.levels[0] - ta.levels[0];
    return a.depth - b.depth || a.tile - b.tile;
  });
  const out: TileNeed[] = [];
  const taken = new Set<number>();
  let points = 0;
  for (const n of order) {
    const t = index.tiles[n.tile];
    if (!t.root && (points + t.points > budget || deps(n.tile).some((j) => !taken.has(j)))) continue;
    points += t.points;
    taken.add(n.tile);
    out.push(n);
  }
  return out;
}

// Points of a resident tile to draw: its prefix down to the threshold (radii non-increasing
// inside a tile); 0 for a dependency outside the view (threshold Infinity).
export function drawCount(radii: ArrayLike<number>, threshold: number): number {
  return Number.isFinite(threshold) ? prefixLength(radii, threshold) : 0;
}

// Resident tiles to evict so that `incoming` more points fit under `budget`: tiles not wanted
// now, least recently wanted first (ties: finer first, then by index). Never the root.
export function evictionOrder(
  resident: ReadonlyMap<number, { points: number; lastWanted: number }>,
  wanted: ReadonlySet<number>,
  index: TileIndex,
  residentPoints: number,
  incoming: number,
  budget: number,
): number[] {
  if (residentPoints + incoming <= budget) return [];
  const candidates = [...resident.entries()]
    .filter(([i]) => i !== 0 && !wanted.has(i))
    .sort((a, b) => a[1].lastWanted - b[1].lastWanted || index.tiles[a[0]].levels[0] - index.tiles[b[0]].levels[0] || a[0] - b[0]);
  const out: number[] = [];
  let total = residentPoints;
  for (const [i, r] of candidates) {
    if (total + incoming <= budget) break;
    out.push(i);
    total -= r.points;
  }
  return total + incoming <= budget ? out : [];
}
