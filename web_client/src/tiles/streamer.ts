// The tile streamer of the viewer (issue 13): keeps the tiles a view needs resident on the GPU
// under a point budget, fetching them coarse first and nearest first, cancelling (AbortController)
// what the view stopped needing, decoding in the Draco worker and evicting least recently wanted
// tiles. Every frame draws the wanted resident tiles whose coarser covering tiles are resident too
// (proto/hierarchy-format.md "Tiles: selection"), so each region shows a prefix of the hierarchy.
// Nothing here waits: fetches resolve into uploads between frames and ask for a redraw.
import { toneUniform, type ColourSettings } from '../viewer/colour';
import { instanceAttrib, type Program } from '../viewer/gl';
import { chunkDrawRanges, chunkTile, noCull, type ChunkedTile, type CullCounts, type TileChunks } from './chunks';
import type { DecodedTile } from './decode_tile';
import type { RefineStats, RefineStreamer } from './refine_stream';
import { evictionOrder, selectTiles, type TileView } from './selection';
import { lazyTileDependencies, type DepsOf, type TileEntry, type TileIndex } from './tile_index';

export const DEFAULT_BUDGET = 2_000_000;
const MAX_IN_FLIGHT = 4;
const MAX_FAILURES = 3;

export type TileFetcher = (entry: TileEntry, signal: AbortSignal) => Promise<ArrayBuffer>;
export type TileDecoder = (bytes: ArrayBuffer, what: string) => Promise<DecodedTile>;

interface Resident {
  points: number;
  lastWanted: number;
  radius: Float32Array;
  chunks: TileChunks;
  buffers: WebGLBuffer[]; // position, normal, radius, [albedo, colour]
}

export interface TileStats {
  budget: number;
  residentPoints: number;
  residentTiles: number;
  peakResidentPoints: number;
  inFlight: number;
  tilesFetched: number;
  bytesFetched: number; // tile bytes received (index.json not counted)
  totalBytes: number; // all tiles of the index
  aborted: number;
  evicted: number;
  failed: number;
  idle: boolean; // every wanted tile resident, nothing in flight
  wanted: string[];
  fetched: string[]; // ids in fetch-completion order
  firstStippleMs: number; // performance.now() at the first frame that drew stipples (−1: none yet)
  bytesAtFirstStipple: number;
  drawnTiles: number;
  viewProjection: number[]; // of the last update (column-major), so a test can check visibility
  refine: RefineStats | null; // finer levels on demand (refine_stream.ts), null without them
  cull: CullCounts; // the last frame: the per-tile prefixes and why the chunks left points out
  chunkCulling: boolean;
}

export class TileStreamer {
  private depsOf: DepsOf;
  private resident = new Map<number, Resident>();
  private inFlight = new Map<number, AbortController>();
  private failures = new Map<number, number>();
  private wanted: Set<number> = new Set();
  private frame = 0;
  private peak = 0;
  private counters = { tilesFetched: 0, bytesFetched: 0, aborted: 0, evicted: 0, failed: 0, drawnTiles: 0 };
  private fetchedIds: string[] = [];
  private firstStippleMs = -1;
  private bytesAtFirstStipple = 0;
  private disposed = false;
  private lastViewProjection: number[] = [];
  hasColour = false;
  // false: every drawable tile draws its whole per-tile prefix (the rule before the chunks) — for
  // measurements only (the picture is the same, more points are submitted).
  chunkCulling = true;
  private cull: CullCounts = noCull();
  refine: RefineStreamer | null = null; // refinement blocks below the finest tiles (issue 13)
  lastError: string | null = null;
  onChange: () => void = () => {};

  private gl: WebGL2RenderingContext | null = null;
  private rootTile: ChunkedTile | null = null;
  rootPosition: Float32Array = new Float32Array(0);

  // `index` may be the head only (parseTileIndexHead: the root alone); completeIndex brings the
  // rest, and until then the view draws the root.
  constructor(
    private idx: TileIndex,
    private readonly fetchTile: TileFetcher,
    private readonly decode: TileDecoder,
    readonly budget = DEFAULT_BUDGET,
  ) {
    this.depsOf = lazyTileDependencies(idx);
  }

  get index(): TileIndex {
    return this.idx;
  }

  // The whole index after its head: the same root entry and header, else an error (nothing changes).
  completeIndex(full: TileIndex): void {
    const [a, b] = [this.idx.tiles[0], full.tiles[0]];
    const same = a.sha256 === b.sha256 && a.bytes === b.bytes && a.points === b.points && full.pointCount === this.idx.pointCount && full.levelCounts.join() === this.idx.levelCounts.join();
    if (!same) throw new Error('tiles/index.json: the whole index disagrees with its head');
    this.idx = full;
    this.depsOf = lazyTileDependencies(full);
    this.onChange();
  }

  get complete(): boolean {
    return !this.idx.partial;
  }

  deps(i: number): number[] {
    return this.depsOf(i);
  }

  // Fetches (unless given its bytes) and decodes the root tile (a complete coarse hierarchy);
  // attach() uploads it.
  async loadRoot(prefetched?: ArrayBuffer): Promise<void> {
    const bytes = prefetched ?? (await this.fetchTile(this.index.tiles[0], new AbortController().signal));
    this.rootTile = await this.checked(0, bytes);
    this.rootPosition = this.rootTile.position;
    this.hasColour = this.rootTile.albedo !== undefined;
  }

  // Binds the streamer to the renderer's context and uploads the root: it can draw from now on.
  attach(gl: WebGL2RenderingContext): void {
    this.gl = gl;
    if (this.rootTile) this.accept(0, this.rootTile);
    this.rootTile = null;
  }

  get residentPoints(): number {
    let s = 0;
    for (const r of this.resident.values()) s += r.points;
    return s;
  }

  private async checked(i: number, bytes: ArrayBuffer): Promise<ChunkedTile> {
    const e = this.index.tiles[i];
    if (bytes.byteLength !== e.bytes) throw new Error(`tiles/${e.file}: ${bytes.byteLength} bytes, the index says ${e.bytes}`);
    if (globalThis.crypto?.subtle) {
      const d = new Uint8Array(await crypto.subtle.digest('SHA-256', bytes));
      const hex = Array.from(d, (b) => b.toString(16).padStart(2, '0')).join('');
      if (hex !== e.sha256) throw new Error(`tiles/${e.file}: SHA-256 differs from the index`);
    }
    this.counters.bytesFetched += bytes.byteLength;
    const t = await this.decode(bytes, `tiles/${e.file}`);
    if (t.count !== e.points) throw new Error(`tiles/${e.file}: ${t.count} points, the index says ${e.points}`);
    for (let k = 0; k < t.count; ++k)
      if (t.level[k] < e.levels[0] || t.level[k] > e.levels[1]) throw new Error(`tiles/${e.file}: point ${k} lies outside its index entry's levels`);
    return 'chunks' in t ? (t as ChunkedTile) : chunkTile(t);
  }

  private accept(i: number, t: ChunkedTile): void {
    const gl = this.gl!;
    const make = (data: ArrayBufferView) => {
      const b = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, b);
      gl.bufferData(gl.ARRAY_BUFFER, data as ArrayBufferView<ArrayBuffer>, gl.STATIC_DRAW);
      return b;
    };
    const buffers = [make(t.position), make(t.normal), make(t.radius)];
    if (t.albedo) {
      buffers.push(make(t.albedo));
      buffers.push(make(t.colour ?? new Uint8Array(3 * t.count).fill(255)));
    }
    this.resident.set(i, { points: t.count, lastWanted: this.frame, radius: t.radius, chunks: t.chunks, buffers });
    this.counters.tilesFetched++;
    this.fetchedIds.push(this.index.tiles[i].id);
    this.peak = Math.max(this.peak, this.residentPoints);
  }

  private evict(i: number): void {
    const r = this.resident.get(i);
    if (!r) return;
    for (const b of r.buffers) this.gl?.deleteBuffer(b);
    this.resident.delete(i);
    this.counters.evicted++;
  }

  private inFlightPoints(): number {
    let s = 0;
    for (const i of this.inFlight.keys()) s += this.index.tiles[i].points;
    return s;
  }

  // Chooses the wanted tiles of this view, cancels and evicts what it does not need, starts fetches.
  update(view: TileView): ReturnType<typeof selectTiles> {
    this.frame++;
    this.lastViewProjection = view.viewProjection ? Array.from(view.viewProjection) : [];
    const needs = selectTiles(this.index, this.depsOf, view, this.budget);
    this.wanted = new Set(needs.map((n) => n.tile));
    for (const i of this.wanted) {
      const r = this.resident.get(i);
      if (r) r.lastWanted = this.frame;
    }
    for (const [i, ctl] of [...this.inFlight]) {
      if (this.wanted.has(i)) continue;
      ctl.abort();
      this.inFlight.delete(i);
      this.counters.aborted++;
    }
    for (const n of needs) {
      if (this.inFlight.size >= MAX_IN_FLIGHT) break;
      const i = n.tile;
      if (this.resident.has(i) || this.inFlight.has(i) || (this.failures.get(i) ?? 0) >= MAX_FAILURES) continue;
      const pts = this.index.tiles[i].points;
      const used = this.residentPoints + this.inFlightPoints();
      const out = evictionOrder(this.resident, this.wanted, this.index, used, pts, this.budget);
      if (used + pts > this.budget && out.length === 0) break;
      out.forEach((j) => this.evict(j));
      this.request(i);
    }
    return needs;
  }

  private request(i: number): void {
    const ctl = new AbortController();
    this.inFlight.set(i, ctl);
    const e = this.index.tiles[i];
    const run = async () => {
      const bytes = await this.fetchTile(e, ctl.signal);
      if (ctl.signal.aborted) return;
      const t = await this.checked(i, bytes);
      if (ctl.signal.aborted || this.disposed) return;
      this.inFlight.delete(i);
      this.accept(i, t);
      this.onChange();
    };
    run().catch((err: unknown) => {
      if (ctl.signal.aborted || this.disposed) return;
      this.inFlight.delete(i);
      this.failures.set(i, (this.failures.get(i) ?? 0) + 1);
      this.counters.failed++;
      this.lastError = err instanceof Error ? err.message : String(err);
      this.onChange();
    });
  }

  private drawable(i: number): boolean {
    return this.resident.has(i) && this.resident.has(0) && this.depsOf(i).every((j) => this.resident.has(j));
  }

  // Updates the selection, then draws every drawable wanted tile down to its prefix. The stipple
  // program is in use with its per-frame uniforms set; returns [points, draw calls].
  draw(gl: WebGL2RenderingContext, p: Program, view: TileView, colour: ColourSettings): [number, number] {
    const needs = this.update(view);
    gl.uniform1i(p.uniforms.get('u_tone') ?? null, toneUniform(colour, this.hasColour));
    gl.uniform1i(p.uniforms.get('u_ink_from_colour') ?? null, colour.inkFromColour && this.hasColour ? 1 : 0);
    const attr = (name: string, buf: WebGLBuffer | undefined, comps: number, bytes: boolean, offset = 0) => instanceAttrib(gl, p.attribs, name, buf, comps, bytes, offset);
    let points = 0;
    let calls = 0;
    this.cull = noCull();
    for (const n of needs) {
      if (!this.drawable(n.tile)) continue;
      const r = this.resident.get(n.tile)!;
      // Without culling: each chunk's prefix at the tile's threshold (the per-tile prefix; the
      // chunks are radius-ordered each, the tile as a whole no longer is).
      const ranges = chunkDrawRanges(r.chunks, r.radius, n.threshold, this.chunkCulling ? view : { ...view, rMinPx: 0, chunkVisible: undefined, cullBack: false }, this.cull);
      for (let k = 0; k < ranges.length; k += 2) {
        const [s, count] = [ranges[k], ranges[k + 1]];
        if (count === 0) continue;
        // No baseInstance in WebGL2: the instance attributes are re-pointed at the range.
        attr('a_position', r.buffers[0], 3, false, 12 * s);
        attr('a_normal', r.buffers[1], 3, false, 12 * s);
        attr('a_radius', r.buffers[2], 1, false, 4 * s);
        attr('a_albedo', r.buffers[3], 1, true, s);
        attr('a_colour', r.buffers[4], 3, true, 3 * s);
        gl.drawArraysInstanced(gl.TRIANGLE_STRIP, 0, 4, count);
        points += count;
        calls++;
      }
    }
    if (this.refine) {
      // Finer levels on demand get what the wanted tiles leave of the budget.
      const tilePoints = needs.reduce((s, n) => s + this.index.tiles[n.tile].points, 0);
      this.refine.gl = gl;
      this.refine.update(view, Math.max(0, this.budget - tilePoints));
      const [rp, rc] = this.refine.draw(gl, attr, view, this.hasColour);
      points += rp;
      calls += rc;
    }
    this.counters.drawnTiles = calls;
    if (points > 0 && this.firstStippleMs < 0) {
      this.firstStippleMs = performance.now();
      this.bytesAtFirstStipple = this.counters.bytesFetched;
    }
    return [points, calls];
  }

  stats(): TileStats {
    const missing = [...this.wanted].some((i) => !this.resident.has(i) && (this.failures.get(i) ?? 0) < MAX_FAILURES);
    return {
      budget: this.budget,
      residentPoints: this.residentPoints,
      residentTiles: this.resident.size,
      peakResidentPoints: this.peak,
      inFlight: this.inFlight.size,
      ...this.counters,
      totalBytes: this.index.totalBytes,
      idle: this.inFlight.size === 0 && !missing && this.complete,
      wanted: [...this.wanted].map((i) => this.index.tiles[i].id),
      fetched: [...this.fetchedIds],
      firstStippleMs: this.firstStippleMs,
      bytesAtFirstStipple: this.bytesAtFirstStipple,
      viewProjection: this.lastViewProjection,
      refine: this.refine?.stats() ?? null,
      cull: { ...this.cull },
      chunkCulling: this.chunkCulling,
    };
  }

  dispose(): void {
    this.disposed = true;
    this.refine?.dispose();
    for (const c of this.inFlight.values()) c.abort();
    this.inFlight.clear();
    for (const i of [...this.resident.keys()]) this.evict(i);
  }
}
