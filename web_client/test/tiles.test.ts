// Issue 13: tiles/index.json parsing, the tile dependencies, the selection rule and the tile
// decoder, on tiles written by the C++ CLI (`stipple build`, skipped when it is not built) and on
// small authored indexes.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { decodeHierarchy } from '../src/draco/decode';
import { decodeTile } from '../src/tiles/decode_tile';
import { drawCount, evictionOrder, selectTiles, type TileView } from '../src/tiles/selection';
import { parseTileOptions, readIndex } from '../src/tiles/source';
import { lazyTileDependencies, parseTileIndex, parseTileIndexHead, tileDependencies, TileIndexError, type TileIndex } from '../src/tiles/tile_index';
import { decoderModule, icosphere } from './draco_fixture';

const cli = process.env.STIPPLE_CLI ?? resolve(__dirname, '../../build/worker/stipple');
const haveCli = existsSync(cli);

const tile = (id: string, level: [number, number], points: number, _first: number, lo: number[], hi: number[], radius: [number, number]) => ({
  id, file: `${id}.drc`, levels: level, points, bbox_min: lo, bbox_max: hi, radius, bytes: 100, sha256: 'a'.repeat(64),
});

// A root with levels 2..3, level 1 in two halves along x (the right one larger), level 0 in four
// small quarters.
function authored(): Record<string, unknown> {
  return {
    format: 'stipple-tiles', version: 2, point_count: 70, root_points: 10, tile_points: 30, level_counts: [20, 40, 8, 2], bbox_min: [-1, -1, 0], bbox_max: [1, 1, 0],
    tiles: [
      tile('root', [2, 3], 10, 0, [-1, -1, 0], [1, 1, 0], [0.4, 0.8]),
      tile('L1-k0', [1, 1], 10, 10, [-1, -1, 0], [0, 1, 0], [0.2, 0.25]),
      tile('L1-k1', [1, 1], 30, 20, [0, -1, 0], [1, 1, 0], [0.2, 0.25]),
      tile('L0-k00', [0, 0], 5, 50, [-1, -1, 0], [0, 0, 0], [0.1, 0.12]),
      tile('L0-k01', [0, 0], 5, 55, [-1, 0, 0], [0, 1, 0], [0.1, 0.12]),
      tile('L0-k10', [0, 0], 5, 60, [0, -1, 0], [1, 0, 0], [0.1, 0.12]),
      tile('L0-k11', [0, 0], 5, 65, [0, 0, 0], [1, 1, 0], [0.1, 0.12]),
    ],
  };
}

const view = (eye: [number, number, number], boxVisible?: TileView['boxVisible']): TileView => ({ eye, focalPx: 1000, near: 0.01, rMinPx: 1, boxVisible });
const ids = (index: TileIndex, list: { tile: number }[]) => list.map((n) => index.tiles[n.tile].id);

describe('tiles/index.json', () => {
  it('parses the authored index and relates each tile to the coarser tiles covering it', () => {
    const index = parseTileIndex(authored());
    expect(index.tiles.map((t) => t.path)).toEqual(['', '0', '1', '00', '01', '10', '11']);
    expect(index.totalBytes).toBe(700);
    const deps = tileDependencies(index);
    expect(deps[1]).toEqual([]);
    expect(deps[3]).toEqual([1]); // L0-k00 lies in L1-k0
    expect(deps[6]).toEqual([2]);
  });

  it('reads the head of an index (header and root) for the first picture, and refuses a head without the root first', () => {
    const head = parseTileIndexHead(authored());
    expect(head.partial).toBe(true);
    expect(head.tiles.map((t) => t.id)).toEqual(['root']);
    expect(head.pointCount).toBe(70);
    expect(head.levelCounts).toEqual([20, 40, 8, 2]);
    expect(parseTileIndex(authored()).partial).toBeUndefined();
    const o = authored();
    (o.tiles as unknown[]).reverse();
    expect(() => parseTileIndexHead(o)).toThrow(TileIndexError);
    const p = authored();
    p.level_counts = [20, 40, 10];
    expect(() => parseTileIndexHead(p)).toThrow(TileIndexError);
  });

  it('computes each tile\'s dependencies lazily, the same as all at once', () => {
    const index = parseTileIndex(authored());
    const of = lazyTileDependencies(index);
    const all = tileDependencies(index);
    for (const i of [6, 0, 3, 1, 6]) expect(of(i)).toEqual(all[i]);
  });

  it('gives the head of a streamed index.json before the rest of its body has arrived', async () => {
    const o = authored();
    const tiles = o.tiles as unknown[];
    delete o.tiles;
    const text = `${JSON.stringify(o).slice(0, -1)},"tiles":[\n${tiles.map((t) => JSON.stringify(t)).join(',\n')}]}`;
    const cut = text.indexOf('\n', text.indexOf('"tiles":[') + 11);
    let more: (() => void) | null = null;
    const body = new ReadableStream<Uint8Array>({
      start(c) {
        c.enqueue(new TextEncoder().encode(text.slice(0, cut)));
        more = () => (c.enqueue(new TextEncoder().encode(text.slice(cut))), c.close());
      },
    });
    const heads: TileIndex[] = [];
    const whole = readIndex(new Response(body), (h) => (heads.push(h), more!()));
    expect(parseTileIndex(await whole).tiles).toHaveLength(7);
    expect(heads.map((h) => h.tiles.length)).toEqual([1]);
    // A body laid out otherwise (tiles not last) gives no head, the whole index still parses.
    const other: TileIndex[] = [];
    const plain = await readIndex(new Response(JSON.stringify({ tiles, ...o })), (h) => other.push(h));
    expect(other).toEqual([]);
    expect(parseTileIndex(plain).tiles).toHaveLength(7);
  });

  it('refuses indexes whose counts, ids or ranges do not add up', () => {
    const bad: ((o: Record<string, unknown>) => void)[] = [
      (o) => (o.point_count = 71),
      (o) => ((o.tiles as Record<string, unknown>[])[3].id = 'L0-k0x'),
      (o) => ((o.tiles as Record<string, unknown>[])[3].points = 19.5),
      (o) => ((o.tiles as Record<string, unknown>[])[4].levels = [1, 1]),
      (o) => ((o.tiles as Record<string, unknown>[])[0].id = 'L3-k'),
      (o) => ((o.tiles as Record<string, unknown>[])[2].file = '../x.drc'),
      (o) => ((o.tiles as Record<string, unknown>[])[5].sha256 = 'zz'),
      (o) => ((o.tiles as Record<string, unknown>[])[6].bbox_min = [2, 0, 0]),
      (o) => (o.format = 'stipple-hierarchy'),
    ];
    for (const f of bad) {
      const o = authored();
      f(o);
      expect(() => parseTileIndex(o)).toThrow(TileIndexError);
    }
  });
});

describe('the tile selection rule', () => {
  const index = parseTileIndex(authored());
  const deps = tileDependencies(index);

  it('takes coarse tiles first, the finest only where they are close enough, within the view', () => {
    // Far away: level 0 (radius 0.12) is below the threshold at depth ~200 (0.2), level 1 above.
    expect(ids(index, selectTiles(index, deps, view([0, 0, 200]), 1e9))).toEqual(['root', 'L1-k0', 'L1-k1']);
    // Close over the quarter x<0, y<0, seeing only the left half: its finest tiles, nearest first.
    const left = (_lo: number[], hi: number[]) => hi[0] < 0.5;
    expect(ids(index, selectTiles(index, deps, view([-0.5, -0.5, 1], left), 1e9))).toEqual(['root', 'L1-k0', 'L0-k00', 'L0-k01']);
  });

  it('cuts at the budget and drops a tile whose coarser covering tile did not fit', () => {
    // 30 points: L1-k1 (30) does not fit, so neither do L0-k10 and L0-k11 (inside it) although
    // they are nearest to the eye and small; the left quarters fit.
    expect(ids(index, selectTiles(index, deps, view([0.5, -0.5, 1]), 30))).toEqual(['root', 'L1-k0', 'L0-k00', 'L0-k01']);
    expect(ids(index, selectTiles(index, deps, view([0.5, -0.5, 1]), 1e9))).toEqual(['root', 'L1-k1', 'L1-k0', 'L0-k10', 'L0-k00', 'L0-k11', 'L0-k01']);
  });

  it('evicts least recently wanted tiles, finer first, never the root or a wanted tile', () => {
    const resident = new Map([[0, { points: 10, lastWanted: 9 }], [1, { points: 10, lastWanted: 3 }], [3, { points: 20, lastWanted: 3 }], [4, { points: 20, lastWanted: 5 }]]);
    expect(evictionOrder(resident, new Set([0, 4]), index, 60, 20, 1000)).toEqual([]);
    expect(evictionOrder(resident, new Set([0, 4]), index, 60, 20, 60)).toEqual([3]);
    expect(evictionOrder(resident, new Set([0, 4]), index, 60, 20, 50)).toEqual([3, 1]);
    expect(evictionOrder(resident, new Set([0, 4]), index, 60, 20, 45)).toEqual([]); // cannot fit: evict nothing
    expect(evictionOrder(resident, new Set([0, 1, 3, 4]), index, 60, 20, 60)).toEqual([]);
  });

  it('draws the prefix of a tile down to the threshold, nothing of a dependency outside the view', () => {
    const radii = Float32Array.from([0.5, 0.4, 0.3, 0.2]);
    expect(drawCount(radii, 0.35)).toBe(2);
    expect(drawCount(radii, Infinity)).toBe(0);
  });

  it('reads the budget and the streaming switch from the URL', () => {
    expect(parseTileOptions(new URLSearchParams(''))).toEqual({ enabled: true, budget: 2_000_000 });
    expect(parseTileOptions(new URLSearchParams('budget=20000&tiles=0'))).toEqual({ enabled: false, budget: 20000 });
    expect(parseTileOptions(new URLSearchParams('budget=5')).budget).toBe(10_000);
    expect(parseTileOptions(new URLSearchParams('budget=x')).budget).toBe(2_000_000);
  });
});

describe.skipIf(!haveCli)('tiles written by `stipple build`', () => {
  const dir = mkdtempSync(join(tmpdir(), 'stipple-tiles-'));
  afterAll(() => rmSync(dir, { recursive: true, force: true }));
  beforeAll(() => {
    const mesh = icosphere(4);
    const lines: string[] = [];
    for (let i = 0; i < mesh.position.length; i += 3) lines.push(`v ${mesh.position[i]} ${mesh.position[i + 1]} ${mesh.position[i + 2]}`);
    for (let i = 0; i < mesh.index.length; i += 3) lines.push(`f ${mesh.index[i] + 1} ${mesh.index[i + 1] + 1} ${mesh.index[i + 2] + 1}`);
    writeFileSync(join(dir, 'sphere.obj'), lines.join('\n') + '\n');
    execFileSync(cli, ['build', join(dir, 'sphere.obj'), '-o', join(dir, 'out'), '--points', '40000', '--seed', '4'], { stdio: 'pipe', timeout: 120000 });
  });

  it('decodes every tile; each tile point is a hierarchy.drc point of its level within the bounds', async () => {
    const raw = JSON.parse(readFileSync(join(dir, 'out', 'tiles', 'index.json'), 'utf8'));
    const index = parseTileIndex(raw);
    expect(index.tiles.length).toBeGreaterThan(3);
    const M = await decoderModule();
    const drc = decodeHierarchy(M, readFileSync(join(dir, 'out', 'hierarchy.drc')));
    // Tiles carry no hierarchy index: match every tile point with the unused hierarchy.drc point
    // of its level in a grid cell around it (cells of the level's largest radius), nearest first.
    const cells = new Array<number>(index.levelCounts.length).fill(0);
    for (let i = 0; i < drc.count; ++i) cells[drc.level[i]] = Math.max(cells[drc.level[i]], drc.radius[i]);
    const key = (x: number, y: number, z: number, l: number) => `${Math.floor(x / cells[l])},${Math.floor(y / cells[l])},${Math.floor(z / cells[l])},${l}`;
    const grid = new Map<string, number[]>();
    for (let i = 0; i < drc.count; ++i) {
      const k = key(drc.position[3 * i], drc.position[3 * i + 1], drc.position[3 * i + 2], drc.level[i]);
      const list = grid.get(k);
      if (list) list.push(i);
      else grid.set(k, [i]);
    }
    const used = new Uint8Array(drc.count);
    const perLevel = new Array<number>(index.levelCounts.length).fill(0);
    for (const [n, e] of index.tiles.entries()) {
      const t = decodeTile(M, readFileSync(join(dir, 'out', 'tiles', e.file)), e.file);
      expect(t.count).toBe(e.points);
      let worst = 0;
      for (let k = 0; k < t.count; ++k) {
        const p = [t.position[3 * k], t.position[3 * k + 1], t.position[3 * k + 2]];
        const cell = cells[t.level[k]];
        let best = -1;
        let bestD = Infinity;
        for (let dx = -1; dx <= 1; ++dx)
          for (let dy = -1; dy <= 1; ++dy)
            for (let dz = -1; dz <= 1; ++dz)
              for (const i of grid.get(key(p[0] + dx * cell, p[1] + dy * cell, p[2] + dz * cell, t.level[k])) ?? []) {
                const d = Math.max(...p.map((v, c) => Math.abs(v - drc.position[3 * i + c])));
                if (!used[i] && d < bestD) [best, bestD] = [i, d];
              }
        if (best < 0) throw new Error(`${e.file}: point ${k} has no hierarchy.drc point of its level near it`);
        used[best] = 1;
        worst = Math.max(worst, bestD);
        perLevel[t.level[k]]++;
      }
      // Both quantized: within the tile's stated bound plus hierarchy.drc's (14 bits over 2).
      expect(worst).toBeLessThan(raw.tiles[n].position_error + 1.3e-4);
    }
    expect(perLevel).toEqual(index.levelCounts);
  });

  it('refuses a truncated tile with an error naming it', async () => {
    const M = await decoderModule();
    const bytes = readFileSync(join(dir, 'out', 'tiles', 'root.drc'));
    expect(() => decodeTile(M, bytes.subarray(0, bytes.length >> 1), 'root.drc')).toThrow(/root\.drc/);
  });
});
