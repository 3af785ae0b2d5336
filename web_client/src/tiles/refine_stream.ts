// The refinement-block streamer (refine.ts for the rule): resident blocks on the GPU under a
// point budget, fetched coarse first then nearest first, at most MAX_IN_FLIGHT at once (the
// server refines two at a time by default), cancelled when no longer wanted, evicted least
// recently wanted first. Nothing here waits: a busy server (503) is asked again after its
// Retry-After, and a fetch resolves into an upload between frames. The next fetches start when
// one settles (against the last view), not at the next frame: a slow frame (seconds on a software
// GPU) must not throttle the pipeline to one block per frame.
import type { DecodedTile } from './decode_tile';
import { blockWanted, childBlocks, makeBlock, type Block, type RefineIndex } from './refine';
import { drawCount, type TileView } from './selection';
import type { Vec3 } from './tile_index';
import { radiusThreshold } from '../lod';

const MAX_IN_FLIGHT = 2;
const MAX_FAILURES = 3;
const FETCH_TIMEOUT_MS = 120_000; // a block that takes longer is dropped and asked again (a failure)
const DRAW_MARGIN_PX = 32; // a stipple reaches at most this far out of its point's pixel

// Whether any stipple of block b can land on screen: its box grown by R and DRAW_MARGIN_PX (at
// its farthest depth) meets the frustum. The selection keeps such blocks resident (its margin is
// wider, for small moves); drawing them would only cost vertex work, on a software GPU seconds.
function onScreen(b: Block, R: number, view: TileView): boolean {
  if (!view.boxVisible) return true;
  const far = Math.hypot(...[0, 1, 2].map((a) => Math.max(Math.abs(b.lo[a] - view.eye[a]), Math.abs(b.hi[a] - view.eye[a]))));
  const m = R + (DRAW_MARGIN_PX * far) / view.focalPx;
  return view.boxVisible(b.lo.map((v) => v - m) as Vec3, b.hi.map((v) => v + m) as Vec3);
}

// null: the block has no points (204).
export type BlockFetcher = (id: string, signal: AbortSignal) => Promise<ArrayBuffer | null | { retryAfterMs: number }>;
export type BlockDecoder = (bytes: ArrayBuffer, what: string) => Promise<DecodedTile>;

interface ResidentBlock {
  block: Block;
  points: number;
  radius: Float32Array;
  children: Block[];
  lastWanted: number;
  buffers: WebGLBuffer[];
}

export interface RefineStats {
  levels: number;
  residentBlocks: number;
  residentPoints: number;
  inFlight: number;
  fetched: number;
  bytesFetched: number;
  busyRetries: number;
  aborted: number;
  evicted: number;
  failed: number;
  drawnPoints: number;
  deepestDrawn: number;
  idle: boolean;
  wanted: string[]; // ids, best first
  missing: string[]; // wanted, fetchable, not resident
  perLevel: [number, number][]; // [candidates, wanted] per level of the last selection
  view: { focalPx: number; near: number; rMinPx: number; eye: number[] } | null;
}

type Attr = (name: string, buf: WebGLBuffer | undefined, comps: number, bytes: boolean) => void;

export class RefineStreamer {
  private resident = new Map<string, ResidentBlock>();
  private inFlight = new Map<string, { ctl: AbortController; block: Block }>();
  private failures = new Map<string, number>();
  private notBefore = 0; // performance.now() before which no fetch starts (Retry-After)
  private wanted: { block: Block; depth: number }[] = [];
  private perLevel: [number, number][] = [];
  private lastView: TileView | null = null;
  private lastBudget = 0;
  private frame = 0;
  private counters = { fetched: 0, bytesFetched: 0, busyRetries: 0, aborted: 0, evicted: 0, failed: 0, drawnPoints: 0, deepestDrawn: 0 };
  private disposed = false;
  gl: WebGL2RenderingContext | null = null;
  onChange: () => void = () => {};

  constructor(
    readonly index: RefineIndex,
    private readonly fetchBlock: BlockFetcher,
    private readonly decode: BlockDecoder,
  ) {}

  get residentPoints(): number {
    let s = 0;
    for (const r of this.resident.values()) s += r.points;
    return s;
  }

  // The wanted blocks of this view: level 1 from the index, deeper ones below resident parents;
  // coarse first, nearest first, cut at `budget` points (a block's size is known after its fetch:
  // the level's resident average stands in before).
  private select(view: TileView, budget: number): { block: Block; depth: number }[] {
    const ix = this.index;
    const out: { block: Block; depth: number }[] = [];
    let frontier = ix.level1.map((xyz) => makeBlock(ix, 1, xyz));
    let used = 0;
    this.perLevel = [];
    this.lastView = view;
    for (let k = 1; k <= ix.levels.length && frontier.length; ++k) {
      const R = ix.levels[k - 1].radius;
      const level = frontier.map((b) => ({ block: b, depth: blockWanted(b, R, view) })).filter((w): w is { block: Block; depth: number } => w.depth !== null);
      level.sort((a, b) => a.depth - b.depth || (a.block.id < b.block.id ? -1 : 1));
      this.perLevel.push([frontier.length, level.length]);
      const next: Block[] = [];
      for (const w of level) {
        const r = this.resident.get(w.block.id);
        const pts = r ? r.points : 4096;
        if (used + pts > budget) continue;
        used += pts;
        out.push(w);
        if (r) next.push(...r.children);
      }
      frontier = next;
    }
    return out;
  }

  // Chooses the wanted blocks, cancels and evicts what is not wanted, starts fetches.
  update(view: TileView, budget: number): void {
    this.frame++;
    this.lastBudget = budget;
    this.wanted = this.select(view, budget);
    const ids = new Set(this.wanted.map((w) => w.block.id));
    for (const id of ids) {
      const r = this.resident.get(id);
      if (r) r.lastWanted = this.frame;
    }
    for (const [id, f] of [...this.inFlight]) {
      if (ids.has(id)) continue;
      f.ctl.abort();
      this.inFlight.delete(id);
      this.counters.aborted++;
    }
    // Evict the least recently wanted blocks beyond the budget.
    const spare = [...this.resident.values()].filter((r) => !ids.has(r.block.id)).sort((a, b) => a.lastWanted - b.lastWanted || b.block.level - a.block.level);
    let total = this.residentPoints;
    for (const r of spare) {
      if (total <= budget) break;
      total -= r.points;
      this.evict(r.block.id);
    }
    if (performance.now() < this.notBefore) return;
    for (const w of this.wanted) {
      if (this.inFlight.size >= MAX_IN_FLIGHT) break;
      const id = w.block.id;
      if (this.resident.has(id) || this.inFlight.has(id) || (this.failures.get(id) ?? 0) >= MAX_FAILURES) continue;
      if (w.block.parent && !this.resident.has(w.block.parent)) continue;
      this.request(w.block);
    }
  }

  private request(b: Block): void {
    const ctl = new AbortController();
    this.inFlight.set(b.id, { ctl, block: b });
    const timer = setTimeout(() => {
      if (this.inFlight.get(b.id)?.ctl !== ctl) return;
      ctl.abort();
      this.inFlight.delete(b.id);
      this.failures.set(b.id, (this.failures.get(b.id) ?? 0) + 1);
      this.counters.failed++;
      console.warn(`refine/${b.id}.drc: timed out`);
      this.pump();
    }, FETCH_TIMEOUT_MS);
    const run = async () => {
      const got = await this.fetchBlock(b.id, ctl.signal);
      if (ctl.signal.aborted || this.disposed) return;
      if (got && 'retryAfterMs' in got) {
        this.inFlight.delete(b.id);
        this.counters.busyRetries++;
        this.notBefore = Math.max(this.notBefore, performance.now() + got.retryAfterMs);
        setTimeout(() => this.pump(), got.retryAfterMs);
        return;
      }
      const bytes = got ? got.byteLength : 0; // before the decoder takes the buffer
      const t = got ? await this.decode(got, `refine/${b.id}.drc`) : null;
      if (ctl.signal.aborted || this.disposed) return;
      this.inFlight.delete(b.id);
      this.counters.bytesFetched += bytes;
      this.accept(b, t);
      this.pump();
    };
    run()
      .catch((err: unknown) => {
        if (ctl.signal.aborted || this.disposed) return;
        this.inFlight.delete(b.id);
        this.failures.set(b.id, (this.failures.get(b.id) ?? 0) + 1);
        this.counters.failed++;
        console.warn(`refine/${b.id}.drc:`, err instanceof Error ? err.message : err);
        this.pump();
      })
      .finally(() => clearTimeout(timer));
  }

  // A fetch settled (or a Retry-After ran out): choose again for the last view and start what it
  // wants now (its children may have become candidates), then ask for a redraw.
  private pump(): void {
    if (this.disposed) return;
    if (this.lastView) this.update(this.lastView, this.lastBudget);
    this.onChange();
  }

  private accept(b: Block, t: DecodedTile | null): void {
    const gl = this.gl;
    const buffers: WebGLBuffer[] = [];
    if (gl && t) {
      for (const data of [t.position, t.normal, t.radius, ...(t.albedo ? [t.albedo, t.colour ?? new Uint8Array(3 * t.count).fill(255)] : [])]) {
        const buf = gl.createBuffer();
        gl.bindBuffer(gl.ARRAY_BUFFER, buf);
        gl.bufferData(gl.ARRAY_BUFFER, data as ArrayBufferView<ArrayBuffer>, gl.STATIC_DRAW);
        buffers.push(buf);
      }
    }
    const children = t ? childBlocks(this.index, b, t.position) : [];
    this.resident.set(b.id, { block: b, points: t?.count ?? 0, radius: t?.radius ?? new Float32Array(0), children, lastWanted: this.frame, buffers });
    this.counters.fetched++;
  }

  private evict(id: string): void {
    const r = this.resident.get(id);
    if (!r) return;
    for (const b of r.buffers) this.gl?.deleteBuffer(b);
    this.resident.delete(id);
    this.counters.evicted++;
  }

  // Draws every wanted resident block whose parent is resident, down to its prefix.
  draw(gl: WebGL2RenderingContext, attr: Attr, view: TileView, hasColour: boolean): [number, number] {
    let points = 0;
    let calls = 0;
    let deepest = 0;
    for (const w of this.wanted) {
      const r = this.resident.get(w.block.id);
      if (!r || r.points === 0 || (w.block.parent && !this.resident.has(w.block.parent))) continue;
      if (!onScreen(w.block, this.index.levels[w.block.level - 1].radius, view)) continue;
      const count = drawCount(r.radius, radiusThreshold(view.rMinPx, w.depth, view.focalPx));
      if (count === 0) continue;
      attr('a_position', r.buffers[0], 3, false);
      attr('a_normal', r.buffers[1], 3, false);
      attr('a_radius', r.buffers[2], 1, false);
      attr('a_albedo', hasColour ? r.buffers[3] : undefined, 1, true);
      attr('a_colour', hasColour ? r.buffers[4] : undefined, 3, true);
      gl.drawArraysInstanced(gl.TRIANGLE_STRIP, 0, 4, count);
      points += count;
      calls++;
      deepest = Math.max(deepest, w.block.level);
    }
    this.counters.drawnPoints = points;
    this.counters.deepestDrawn = deepest;
    return [points, calls];
  }

  stats(): RefineStats {
    const missing = this.wanted.filter((w) => !this.resident.has(w.block.id) && (this.failures.get(w.block.id) ?? 0) < MAX_FAILURES && (!w.block.parent || this.resident.has(w.block.parent))).map((w) => w.block.id);
    return {
      levels: this.index.levels.length,
      residentBlocks: this.resident.size,
      residentPoints: this.residentPoints,
      inFlight: this.inFlight.size,
      ...this.counters,
      idle: this.inFlight.size === 0 && missing.length === 0 && performance.now() >= this.notBefore,
      wanted: this.wanted.map((w) => w.block.id),
      missing,
      perLevel: this.perLevel,
      view: this.lastView && { focalPx: this.lastView.focalPx, near: this.lastView.near, rMinPx: this.lastView.rMinPx, eye: [...this.lastView.eye] },
    };
  }

  dispose(): void {
    this.disposed = true;
    for (const f of this.inFlight.values()) f.ctl.abort();
    this.inFlight.clear();
    for (const id of [...this.resident.keys()]) this.evict(id);
  }
}
