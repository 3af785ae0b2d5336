// Refinement blocks in the viewer (src/tiles/refine.ts): the index parser refuses malformed
// input, block addresses and parents follow proto/hierarchy-format.md, children are kept only
// where the parent has points, and the selection rule wants a level only close enough.
import { describe, expect, it } from 'vitest';
import { blockWanted, childBlocks, makeBlock, parseRefineIndex, type RefineIndex } from '../src/tiles/refine';
import type { TileView } from '../src/tiles/selection';

const INDEX = {
  format: 'stipple-refinement',
  version: 1,
  origin: [-1, -1, -1],
  side: 2,
  levels: [
    { level: 1, radius: 0.01, block_depth: 1 },
    { level: 2, radius: 0.005, block_depth: 2 },
    { level: 3, radius: 0.0025, block_depth: 2 },
  ],
  level1_blocks: [[0, 0, 0], [1, 1, 1]],
};

// Looking down -z from (0, 0, eyeZ) with a 90° vertical field of view on a 512 px canvas.
function view(eyeZ: number): TileView {
  const f = 1; // P[1][1] = 1 / tan(45°)
  // Column-major view-projection whose row 3 gives w = eyeZ - z (the eye depth).
  const vp = [f, 0, 0, 0, 0, f, 0, 0, 0, 0, -1, -1, 0, 0, 0, eyeZ];
  return { eye: [0, 0, eyeZ], focalPx: 256 * f, near: 0.01, rMinPx: 1, viewProjection: vp };
}

describe('refinement blocks', () => {
  const ix: RefineIndex = parseRefineIndex(INDEX);

  it('parses the index and refuses malformed ones', () => {
    expect(ix.levels.map((l) => l.blockDepth)).toEqual([1, 2, 2]);
    expect(ix.level1).toEqual([[0, 0, 0], [1, 1, 1]]);
    expect(() => parseRefineIndex({ ...INDEX, format: 'x' })).toThrow();
    expect(() => parseRefineIndex({ ...INDEX, side: -1 })).toThrow();
    expect(() => parseRefineIndex({ ...INDEX, level1_blocks: [[2, 0, 0]] })).toThrow();
    expect(() => parseRefineIndex({ ...INDEX, levels: [{ level: 2, radius: 1, block_depth: 0 }] })).toThrow();
  });

  it('addresses blocks and their parents', () => {
    const b = makeBlock(ix, 2, [3, 1, 2]);
    expect(b.id).toBe('2-3-1-2');
    expect(b.lo).toEqual([0.5, -0.5, 0]);
    expect(b.hi).toEqual([1, 0, 0.5]);
    expect(b.parent).toBe('1-1-0-1');
    expect(makeBlock(ix, 3, [3, 1, 2]).parent).toBe('2-3-1-2'); // same depth: same box
    expect(makeBlock(ix, 1, [0, 0, 0]).parent).toBeNull();
  });

  it('keeps the children that hold a point of the parent', () => {
    const parent = makeBlock(ix, 1, [1, 1, 1]); // [0, 1]^3
    const kids = childBlocks(ix, parent, new Float32Array([0.25, 0.25, 0.25, 0.75, 0.75, 0.25]));
    expect(kids.map((k) => k.id).sort()).toEqual(['2-2-2-2', '2-3-3-2']);
    expect(childBlocks(ix, parent, new Float32Array(0))).toEqual([]);
    const same = childBlocks(ix, makeBlock(ix, 2, [2, 2, 2]), new Float32Array([0.1, 0.1, 0.1]));
    expect(same.map((k) => k.id)).toEqual(['3-2-2-2']);
    expect(childBlocks(ix, makeBlock(ix, 3, [2, 2, 2]), new Float32Array([0.1, 0.1, 0.1]))).toEqual([]);
  });

  it('wants a level only where its radius projects above r_min, nearer blocks first', () => {
    const b = makeBlock(ix, 2, [2, 2, 3]); // z in [0.5, 1]
    expect(blockWanted(b, 0.005, view(100))).toBeNull(); // 0.005 * 256 / 99 px < 1 px
    const near = blockWanted(b, 0.005, view(1.5));
    expect(near).not.toBeNull();
    const far = blockWanted(makeBlock(ix, 2, [2, 2, 0]), 0.005, view(1.5)); // z in [-1, -0.5]
    expect(far === null || far > near!).toBe(true);
    expect(blockWanted(b, 0.005, { ...view(1.5), boxVisible: () => false })).toBeNull();
    expect(blockWanted(b, 0.005, view(-5))).toBeNull(); // behind the eye
  });
});
