// The refinement-block streamer (src/tiles/refine_stream.ts) without a browser: a fetcher that
// answers when the test says so (points, 204 or 503) and a decoder that puts one point at the
// centre of each block. The deep-zoom stall (docs/BENCHMARKS.md "Tone under zoom"): on a software
// GPU a frame took seconds, and the streamer only asked for blocks from a frame's update(), so the
// pipeline crawled at one block per frame and stopped when frames did. Now a settled fetch starts
// the next ones against the last view: one update() must reach every block the view wants.
import { describe, expect, it } from 'vitest';
import type { DecodedTile } from '../src/tiles/decode_tile';
import { makeBlock, parseRefineIndex, type RefineIndex } from '../src/tiles/refine';
import { RefineStreamer } from '../src/tiles/refine_stream';
import type { TileView } from '../src/tiles/selection';

const INDEX = {
  format: 'stipple-refinement',
  version: 1,
  origin: [-1, -1, -1],
  side: 2,
  levels: [
    { level: 1, radius: 0.01, block_depth: 1 },
    { level: 2, radius: 0.005, block_depth: 2 },
    { level: 3, radius: 0.0025, block_depth: 3 },
  ],
  level1_blocks: [[0, 0, 1], [1, 1, 1], [0, 1, 1], [1, 0, 1]],
};

// Looking down -z from (0, 0, 1.3) with a 90° vertical field of view on a 512 px canvas.
const VIEW: TileView = { eye: [0, 0, 1.3], focalPx: 256, near: 0.01, rMinPx: 1, viewProjection: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1, -1, 0, 0, 0, 1.3] };

type Answer = ArrayBuffer | null | { retryAfterMs: number };
interface Pending {
  id: string;
  answer: (a: Answer) => void;
}

// A streamer whose fetches wait in `pending` until answered; `empty` blocks answer 204.
function harness(ix: RefineIndex) {
  const pending: Pending[] = [];
  const asked: string[] = [];
  const fetcher = (id: string, signal: AbortSignal) =>
    new Promise<Answer>((resolve, reject) => {
      asked.push(id);
      pending.push({ id, answer: resolve });
      signal.addEventListener('abort', () => reject(new DOMException('aborted', 'AbortError')));
    });
  // Each block decodes to one point at its centre (so each has exactly one child with surface).
  const decoder = async (bytes: ArrayBuffer): Promise<DecodedTile> => {
    const id = new TextDecoder().decode(bytes);
    const [k, x, y, z] = id.split('-').map(Number);
    const b = makeBlock(ix, k, [x, y, z]);
    const c = [0, 1, 2].map((a) => (b.lo[a] + b.hi[a]) / 2);
    return { count: 1, position: new Float32Array(c), normal: new Float32Array([0, 0, 1]), radius: new Float32Array([ix.levels[k - 1].radius]), level: new Int32Array([0]) };
  };
  const s = new RefineStreamer(ix, fetcher, decoder);
  return { s, pending, asked };
}

const settle = () => new Promise((r) => setTimeout(r, 0));
const bytesOf = (id: string) => new TextEncoder().encode(id).buffer;

// Answers every pending fetch (204 for ids in `empty`) until none is left; `frame` runs between
// answers when given (the frame-driven reference).
async function drain(h: ReturnType<typeof harness>, empty: Set<string>, frame?: () => void): Promise<void> {
  for (let guard = 0; guard < 1000; ++guard) {
    await settle();
    const p = h.pending.shift();
    if (!p) return;
    p.answer(empty.has(p.id) ? null : bytesOf(p.id));
    await settle();
    frame?.();
  }
  throw new Error('the streamer never settled');
}

describe('refinement streamer', () => {
  const ix = parseRefineIndex(INDEX);
  const empty = new Set(['1-0-1-1']); // a 204 block: no points, no children

  it('reaches every wanted block from one update(): a settled fetch starts the next ones', async () => {
    const ref = harness(ix);
    ref.s.update(VIEW, 1_000_000);
    await drain(ref, empty, () => ref.s.update(VIEW, 1_000_000));
    const wanted = ref.s.stats();
    expect(wanted.idle).toBe(true);
    expect(wanted.wanted.some((id) => id.startsWith('3-'))).toBe(true); // three levels deep

    const one = harness(ix);
    let redraws = 0;
    one.s.onChange = () => redraws++;
    one.s.update(VIEW, 1_000_000); // the only frame: the next one takes "seconds"
    expect(one.asked.length).toBe(2); // MAX_IN_FLIGHT
    await drain(one, empty);
    const st = one.s.stats();
    expect(st.inFlight).toBe(0);
    expect(st.missing).toEqual([]);
    expect(st.idle).toBe(true);
    expect([...one.asked].sort()).toEqual([...ref.asked].sort());
    expect(st.residentBlocks).toBe(wanted.residentBlocks);
    expect(st.failed).toBe(0);
    expect(redraws).toBe(one.asked.length); // each arrival asks for a redraw
  });

  it('asks a busy server again after its Retry-After without a frame', async () => {
    const h = harness(ix);
    h.s.update(VIEW, 1_000_000);
    await settle();
    const first = h.pending.shift()!;
    first.answer({ retryAfterMs: 20 });
    await settle();
    expect(h.s.stats().busyRetries).toBe(1);
    expect(h.asked.filter((id) => id === first.id).length).toBe(1); // not before Retry-After
    await new Promise((r) => setTimeout(r, 60));
    expect(h.asked.filter((id) => id === first.id).length).toBe(2);
    await drain(h, empty);
    expect(h.s.stats().idle).toBe(true);
  });

  it('stops fetching what the view no longer wants and never restarts it unasked', async () => {
    const h = harness(ix);
    h.s.update(VIEW, 1_000_000);
    await settle();
    const far: TileView = { ...VIEW, eye: [0, 0, 100], viewProjection: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1, -1, 0, 0, 0, 100] };
    h.s.update(far, 1_000_000); // nothing is wanted from 100 away
    const st = h.s.stats();
    expect(st.wanted).toEqual([]);
    expect(st.inFlight).toBe(0);
    expect(st.aborted).toBe(2);
    await settle();
    expect(h.asked.length).toBe(2);
    expect(st.idle).toBe(true);
  });

  it('draws only the resident blocks whose stipples can reach the screen', async () => {
    const h = harness(ix);
    h.s.update(VIEW, 1_000_000);
    await drain(h, empty, () => h.s.update(VIEW, 1_000_000));
    let calls = 0;
    const gl = { drawArraysInstanced: () => calls++ } as unknown as WebGL2RenderingContext;
    const attr = () => {};
    const all = h.s.draw(gl, attr, VIEW, false)[1];
    expect(all).toBe(calls);
    expect(all).toBeGreaterThan(4);
    calls = 0;
    // Only the half-space x > 0 is on screen now (the selection is unchanged: the same view).
    const right: TileView = { ...VIEW, boxVisible: (_lo, hi) => hi[0] > 0 };
    const some = h.s.draw(gl, attr, right, false)[1];
    expect(some).toBeGreaterThan(0);
    expect(some).toBeLessThan(all);
    expect(h.s.draw(gl, attr, { ...VIEW, boxVisible: () => false }, false)[1]).toBe(0);
  });
});
