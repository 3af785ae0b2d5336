// Where the viewer's points come from (issue 13): the streamed tiles of a job when it has
// tiles/index.json, else the whole hierarchy.drc. The viewer page sees only a PointSource.
import { problemFromResponse, type ApiClient } from '../api';
import { decodeTileInWorker } from '../draco/client';
import type { DecodedHierarchy } from '../draco/decode';
import type { StippleRenderer } from '../viewer/renderer';
import { openRefineStream } from './refine_stream_open';
import { DEFAULT_BUDGET, TileStreamer } from './streamer';
import { parseTileIndex, parseTileIndexHead, type TileIndex, type Vec3 } from './tile_index';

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

// The first tile requests of a job, started as soon as the viewer opens (before the job itself
// is read): index.json and root.drc (its name is fixed). A job without tiles, or not finished,
// answers 4xx and openTileStream asks again.
export interface TilePrefetch {
  index: Promise<Response | null>;
  root: Promise<ArrayBuffer>;
  abort: AbortController;
}

const tilesBase = (id: string) => `/v1/jobs/${encodeURIComponent(id)}/tiles/`;

async function fetchTileFile(api: ApiClient, id: string, file: string, signal: AbortSignal): Promise<ArrayBuffer> {
  const r = await fetch(api.url(`${tilesBase(id)}${file}`), { signal });
  if (!r.ok) throw await problemFromResponse(r);
  return r.arrayBuffer();
}

export function prefetchTiles(api: ApiClient, id: string): TilePrefetch {
  const abort = new AbortController();
  const root = fetchTileFile(api, id, 'root.drc', abort.signal);
  root.catch(() => {}); // awaited by openTileStream, or abandoned
  const index = fetch(api.url(`${tilesBase(id)}index.json`), { signal: abort.signal }).catch(() => null);
  return { index, root, abort };
}

// Reads index.json as it arrives: `onHead` gets the head (header + root entry, parseTileIndexHead)
// as soon as the first tile's line is in — the writer puts `tiles` last, one tile per line, root
// first (proto/hierarchy-format.md) — and the promise the whole parsed body. A body laid out
// otherwise gives no head; the whole index then serves for both.
export async function readIndex(res: Response, onHead: (head: TileIndex) => void): Promise<unknown> {
  const parts: string[] = [];
  let headDone = false;
  const tryHead = () => {
    const text = parts.join('');
    const at = text.indexOf('"tiles":[');
    const open = at < 0 ? -1 : text.indexOf('{', at);
    const close = open < 0 ? -1 : text.indexOf('}', open);
    if (close < 0) return text.length > 65536; // give up on a head that large
    try {
      onHead(parseTileIndexHead(JSON.parse(`${text.slice(0, at)}"tiles":[${text.slice(open, close + 1)}]}`)));
    } catch {
      // not our layout: the whole index decides
    }
    return true;
  };
  const reader = res.body?.getReader();
  if (!reader) return res.json();
  const dec = new TextDecoder();
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    parts.push(dec.decode(value, { stream: true }));
    if (!headDone) headDone = tryHead();
  }
  parts.push(dec.decode());
  try {
    return JSON.parse(parts.join(''));
  } catch {
    throw new Error('tiles/index.json: not JSON');
  }
}

export interface TileStreamOpen {
  streamer: TileStreamer;
  whole: Promise<void>; // the whole index in (the streamer completed), or why not
}

// The job's tile streamer with its root tile decoded, or null when the job has no tiles (404:
// built before tiles existed, or with --no-tiles) so the caller reads hierarchy.drc instead.
// It resolves with the head of index.json and root.drc (requested together): the first picture
// needs no more; the rest of the index completes the streamer (`whole`) and then the refinement
// stream is opened. A malformed index or root rejects (before) or rejects `whole` (after).
export async function openTileStream(api: ApiClient, id: string, budget: number, refine = true, early?: TilePrefetch): Promise<TileStreamOpen | null> {
  const fetchTile = (e: { file: string }, signal: AbortSignal) => fetchTileFile(api, id, e.file, signal);
  let res = early ? await early.index : null;
  let root = early?.root;
  if (!res || !res.ok) {
    early?.abort.abort();
    const rootCtl = new AbortController();
    root = fetchTileFile(api, id, 'root.drc', rootCtl.signal);
    root.catch(() => {});
    res = await fetch(api.url(`${tilesBase(id)}index.json`));
    if (!res.ok) rootCtl.abort();
  }
  if (res.status === 404) return null;
  if (!res.ok) throw await problemFromResponse(res);
  let resolveHead: (i: TileIndex) => void = () => {};
  const head = new Promise<TileIndex>((r) => (resolveHead = r));
  const body = readIndex(res, (h) => resolveHead(h));
  const full = body.then((b) => parseTileIndex(b));
  full.catch(() => {});
  const first = await Promise.race([head, full]);
  performance.mark('stipple:index-head');
  const s = new TileStreamer(first, fetchTile, decodeTileInWorker, budget);
  await s.loadRoot(await root!);
  performance.mark('stipple:root-decoded');
  const whole = full.then((index) => {
    if (index !== first) s.completeIndex(index);
    performance.mark('stipple:index-whole');
    if (refine) void openRefineStream(api, id, s); // finer levels on demand, when the server offers them
  });
  return { streamer: s, whole };
}
