// tiles/index.json (proto/hierarchy-format.md "Tiles"): parsing with the same consistency rules
// as the C++ reader, and the kd-tree relations between tiles that the selection rule needs
// (a tile is drawable only when every coarser tile covering its region is resident).
// Pure functions only, unit tested without a browser.

export type Vec3 = [number, number, number];

export interface TileEntry {
  id: string; // `root` or `L<level>-k<path>`
  file: string; // `<id>.drc`
  levels: [number, number]; // [level_min, level_max]
  points: number;
  bboxMin: Vec3;
  bboxMax: Vec3;
  radius: [number, number]; // [smallest, largest]
  bytes: number;
  sha256: string;
  root: boolean;
  path: string; // kd-tree path (0/1 per branch) of a finer tile; '' for the root
}

export interface TileIndex {
  pointCount: number;
  levelCounts: number[];
  bboxMin: Vec3;
  bboxMax: Vec3;
  tiles: TileEntry[]; // root first
  totalBytes: number; // summed over all tiles
  partial?: boolean; // the head only (parseTileIndexHead): the header and the root tile
}

export class TileIndexError extends Error {
  constructor(message: string) {
    super(`tiles/index.json: ${message}`);
    this.name = 'TileIndexError';
  }
}

const ID_RE = /^(?:root|L(\d{1,4})-k([01]{0,64}))$/;
const MAX_TILE_POINTS = 1 << 20;

function int(v: unknown, what: string, min = 0, max = Number.MAX_SAFE_INTEGER): number {
  if (typeof v !== 'number' || !Number.isInteger(v) || v < min || v > max) throw new TileIndexError(`${what} is not an integer in [${min}, ${max}]`);
  return v;
}

function num(v: unknown, what: string): number {
  if (typeof v !== 'number' || !Number.isFinite(v)) throw new TileIndexError(`${what} is not a finite number`);
  return v;
}

function vec3(v: unknown, what: string): Vec3 {
  if (!Array.isArray(v) || v.length !== 3) throw new TileIndexError(`${what} is not 3 numbers`);
  return [num(v[0], what), num(v[1], what), num(v[2], what)];
}

function pair(v: unknown, what: string, integer: boolean): [number, number] {
  if (!Array.isArray(v) || v.length !== 2) throw new TileIndexError(`${what} is not 2 numbers`);
  const a = integer ? int(v[0], what, 0, 1023) : num(v[0], what);
  const b = integer ? int(v[1], what, 0, 1023) : num(v[1], what);
  if (a > b) throw new TileIndexError(`${what} is not [low, high]`);
  return [a, b];
}

function parseTile(t: unknown, k: number, pointCount: number): TileEntry {
  if (!t || typeof t !== 'object') throw new TileIndexError(`tile ${k} is not an object`);
  const o = t as Record<string, unknown>;
  const id = typeof o.id === 'string' ? o.id : '';
  const m = ID_RE.exec(id);
  if (!m) throw new TileIndexError(`tile ${k} has a malformed id`);
  if (o.file !== `${id}.drc`) throw new TileIndexError(`tile ${id}: file is not ${id}.drc`);
  const levels = pair(o.levels, `tile ${id} levels`, true);
  const root = id === 'root';
  if (!root && (levels[0] !== levels[1] || levels[0] !== Number(m[1]))) throw new TileIndexError(`tile ${id}: levels disagree with its id`);
  const points = int(o.points, `tile ${id} points`, 1, Math.min(MAX_TILE_POINTS, pointCount));
  const bboxMin = vec3(o.bbox_min, `tile ${id} bbox_min`);
  const bboxMax = vec3(o.bbox_max, `tile ${id} bbox_max`);
  if (bboxMin.some((v, i) => v > bboxMax[i])) throw new TileIndexError(`tile ${id}: bbox_min exceeds bbox_max`);
  const radius = pair(o.radius, `tile ${id} radius`, false);
  const bytes = int(o.bytes, `tile ${id} bytes`, 1, 1 << 30);
  const sha256 = typeof o.sha256 === 'string' && /^[0-9a-f]{64}$/.test(o.sha256) ? o.sha256 : '';
  if (!sha256) throw new TileIndexError(`tile ${id}: sha256 is not 64 hex digits`);
  return { id, file: `${id}.drc`, levels, points, bboxMin, bboxMax, radius, bytes, sha256, root, path: root ? '' : m[2] };
}

function parseHeader(body: unknown): { o: Record<string, unknown>; pointCount: number; levelCounts: number[]; bboxMin: Vec3; bboxMax: Vec3 } {
  if (!body || typeof body !== 'object') throw new TileIndexError('not a JSON object');
  const o = body as Record<string, unknown>;
  if (o.format !== 'stipple-tiles') throw new TileIndexError('format is not "stipple-tiles"');
  // Version 2: tiles without a per-point hierarchy index (version 1 was the first slice's).
  if (o.version !== 2) throw new TileIndexError('unsupported version');
  const pointCount = int(o.point_count, 'point_count', 1);
  if (!Array.isArray(o.level_counts) || o.level_counts.length < 1 || o.level_counts.length > 1024) throw new TileIndexError('level_counts is not a list of 1..1024 counts');
  const levelCounts = o.level_counts.map((c, l) => int(c, `level_counts[${l}]`));
  if (levelCounts.reduce((a, b) => a + b, 0) !== pointCount) throw new TileIndexError('level_counts do not sum to point_count');
  if (!Array.isArray(o.tiles) || o.tiles.length < 1) throw new TileIndexError('tiles is not a non-empty list');
  return { o, pointCount, levelCounts, bboxMin: vec3(o.bbox_min, 'bbox_min'), bboxMax: vec3(o.bbox_max, 'bbox_max') };
}

// The head of an index: its header and its first tile, which must be the root (checked as in
// parseTileIndex); enough for the first picture. `tiles` holds the root only, `partial` is set.
export function parseTileIndexHead(body: unknown): TileIndex {
  const { o, pointCount, levelCounts, bboxMin, bboxMax } = parseHeader(body);
  const root = parseTile((o.tiles as unknown[])[0], 0, pointCount);
  if (!root.root) throw new TileIndexError('the root tile is not first and alone');
  if (root.levels[1] >= levelCounts.length) throw new TileIndexError('tile root: level beyond level_counts');
  return { pointCount, levelCounts, bboxMin, bboxMax, tiles: [root], totalBytes: root.bytes, partial: true };
}

// Parses and checks the index (structure, ids, sums); throws TileIndexError naming the problem.
export function parseTileIndex(body: unknown): TileIndex {
  const { o, pointCount, levelCounts, bboxMin, bboxMax } = parseHeader(body);
  const tiles = (o.tiles as unknown[]).map((t, k) => parseTile(t, k, pointCount));
  if (!tiles[0].root || tiles.slice(1).some((t) => t.root)) throw new TileIndexError('the root tile is not first and alone');
  const ids = new Set(tiles.map((t) => t.id));
  if (ids.size !== tiles.length) throw new TileIndexError('tile ids repeat');
  let sum = 0;
  const perLevel = new Array<number>(levelCounts.length).fill(0);
  for (const t of tiles) {
    sum += t.points;
    if (t.levels[1] >= levelCounts.length) throw new TileIndexError(`tile ${t.id}: level beyond level_counts`);
    if (!t.root) perLevel[t.levels[0]] += t.points;
  }
  if (sum !== pointCount) throw new TileIndexError('the tiles\' points do not sum to point_count');
  if (perLevel.some((c, l) => c > levelCounts[l])) throw new TileIndexError('a level\'s tiles hold more points than level_counts says');
  const totalBytes = tiles.reduce((a, t) => a + t.bytes, 0);
  return { pointCount, levelCounts, bboxMin, bboxMax, tiles, totalBytes };
}

// For every tile, the tiles it depends on: the finer tiles of a coarser level whose kd-tree node
// is an ancestor or a descendant of its own (together they hold exactly that level's points in
// the tile's region). The root depends on nothing; every finer tile also depends on the root
// (index 0, not listed). Sorted paths make descendants a contiguous run.
export function tileDependencies(index: TileIndex): number[][] {
  const of = lazyTileDependencies(index);
  return index.tiles.map((_, i) => of(i));
}

export type DepsOf = (i: number) => number[];

// tileDependencies one tile at a time, each computed when first asked for and kept (the first
// picture needs a few tiles' dependencies, not all of them).
export function lazyTileDependencies(index: TileIndex): DepsOf {
  const tiles = index.tiles;
  const memo: (number[] | undefined)[] = [[]];
  let byPath: Map<string, number[]> | null = null;
  let sorted: number[] = [];
  const lowerBound = (p: string) => {
    let lo = 0;
    let hi = sorted.length;
    while (lo < hi) {
      const mid = (lo + hi) >>> 1;
      if (tiles[sorted[mid]].path < p) lo = mid + 1;
      else hi = mid;
    }
    return lo;
  };
  const build = (): Map<string, number[]> => {
    const m = new Map<string, number[]>();
    for (let i = 1; i < tiles.length; ++i) {
      const list = m.get(tiles[i].path);
      if (list) list.push(i);
      else m.set(tiles[i].path, [i]);
    }
    sorted = Array.from({ length: tiles.length - 1 }, (_, k) => k + 1).sort((a, b) => (tiles[a].path < tiles[b].path ? -1 : tiles[a].path > tiles[b].path ? 1 : a - b));
    return m;
  };
  return (i: number) => {
    const known = memo[i];
    if (known) return known;
    byPath ??= build();
    const t = tiles[i];
    const out: number[] = [];
    for (let len = 0; len < t.path.length; ++len)
      for (const j of byPath.get(t.path.slice(0, len)) ?? []) if (tiles[j].levels[0] > t.levels[0]) out.push(j);
    for (let k = lowerBound(t.path); k < sorted.length && tiles[sorted[k]].path.startsWith(t.path); ++k) {
      const j = sorted[k];
      if (tiles[j].levels[0] > t.levels[0]) out.push(j);
    }
    memo[i] = out.sort((a, b) => a - b);
    return memo[i];
  };
}

// Distance from `eye` to the box [lo - grow, hi + grow] (0 inside).
export function boxDistance(eye: readonly number[], lo: Vec3, hi: Vec3, grow: number): number {
  let d2 = 0;
  for (let k = 0; k < 3; ++k) {
    const v = eye[k] < lo[k] - grow ? lo[k] - grow - eye[k] : eye[k] > hi[k] + grow ? eye[k] - hi[k] - grow : 0;
    d2 += v * v;
  }
  return Math.sqrt(d2);
}
