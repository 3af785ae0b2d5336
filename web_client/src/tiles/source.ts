// Where the viewer's points come from (issue 13): the streamed tiles of a job when it has
// tiles/index.json, else the whole hierarchy.drc. The viewer page sees only a PointSource.
import { problemFromResponse, type ApiClient } from '../api';
import { decodeTileInWorker } from '../draco/client';
import type { DecodedHierarchy } from '../draco/decode';
import type { StippleRenderer } from '../viewer/renderer';
import { openRefineStream } from './refine_stream_open';
import { DEFAULT_BUDGET, TileStreamer } from './streamer';
import { parseTileIndex, type Vec3 } from './tile_index';

export interface PointSource {
  count: number; // points in the hierarchy
  levels: number;
  bboxMin: Vec3;
  bboxMax: Vec3;
  position: Float32Array; // points for the farthest-point radius (all, or the root tile's)
  sorted: boolean; // radius order holds (the prefix LOD applies)
  streamer: TileStreamer | null;
  install(r: StippleRenderer): void;
}

export function hierarchySource(h: DecodedHierarchy): PointSource {
  return { count: h.count, levels: h.levelCounts.length, bboxMin: h.bboxMin, bboxMax: h.bboxMax, position: h.position, sorted: h.sorted, streamer: null, install: (r) => r.setHierarchy(h) };
}

export function tileSource(s: TileStreamer): PointSource {
  const i = s.index;
  return { count: i.pointCount, levels: i.levelCounts.length, bboxMin: i.bboxMin, bboxMax: i.bboxMax, position: s.rootPosition, sorted: true, streamer: s, install: (r) => r.setTiles(s) };
}

// URL keys: `tiles=0` reads hierarchy.drc whole (no streaming); `budget=N` points resident on the
// GPU (default 2,000,000; clamped to [10,000, 50,000,000]).
export interface TileOptions {
  enabled: boolean;
  budget: number;
}

export const BUDGET_MIN = 10_000;
export const BUDGET_MAX = 50_000_000;

export function parseTileOptions(q: URLSearchParams): TileOptions {
  const b = Number(q.get('budget'));
  const budget = q.has('budget') && Number.isFinite(b) ? Math.round(Math.min(BUDGET_MAX, Math.max(BUDGET_MIN, b))) : DEFAULT_BUDGET;
  const t = q.get('tiles');
  return { enabled: !(t === '0' || t === 'false'), budget };
}

export function serializeTileOptions(o: TileOptions, q: URLSearchParams): void {
  if (!o.enabled) q.set('tiles', '0');
  if (o.budget !== DEFAULT_BUDGET) q.set('budget', String(o.budget));
}

// The job's tile streamer with its root tile decoded, or null when the job has no tiles (404:
// built before tiles existed, or with --no-tiles) so the caller reads hierarchy.drc instead.
// root.drc is requested together with index.json (its name is fixed), so the first stipple waits
// for the slower of the two, not for both in a row; it is checked against the index on arrival.
export async function openTileStream(api: ApiClient, id: string, budget: number, refine = true): Promise<TileStreamer | null> {
  const base = `/v1/jobs/${encodeURIComponent(id)}/tiles/`;
  const fetchTile = async (e: { file: string }, signal: AbortSignal) => {
    const r = await fetch(api.url(`${base}${e.file}`), { signal });
    if (!r.ok) throw await problemFromResponse(r);
    return r.arrayBuffer();
  };
  const rootCtl = new AbortController();
  const root = fetchTile({ file: 'root.drc' }, rootCtl.signal);
  root.catch(() => {}); // awaited below, or abandoned when there are no tiles
  const res = await fetch(api.url(`${base}index.json`));
  if (!res.ok) rootCtl.abort();
  if (res.status === 404) return null;
  if (!res.ok) throw await problemFromResponse(res);
  let body: unknown;
  try {
    body = await res.json();
  } catch {
    rootCtl.abort();
    throw new Error('tiles/index.json: not JSON');
  }
  let index;
  try {
    index = parseTileIndex(body);
  } catch (e) {
    rootCtl.abort();
    throw e;
  }
  const s = new TileStreamer(index, fetchTile, decodeTileInWorker, budget);
  await s.loadRoot(await root);
  if (refine) void openRefineStream(api, id, s); // finer levels on demand, when the server offers them
  return s;
}
