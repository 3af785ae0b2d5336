import { describe, expect, it } from 'vitest';
import {
  buildChunks,
  fadeFromLevelCounts,
  focalLengthPx,
  isNonIncreasing,
  minRadiusPx,
  prefixForLevel,
  prefixLength,
  radiusThreshold,
  selectRanges,
  totalCount,
} from '../src/lod';

// A deterministic hierarchy: points on a unit sphere (golden spiral), level sizes growing by 4,
// radius per level from its spacing, sorted largest first.
function sphereHierarchy(levels: number): { position: Float32Array; radius: Float32Array; counts: number[] } {
  const counts: number[] = [];
  for (let l = levels - 1; l >= 0; --l) counts[l] = 12 * 4 ** (levels - 1 - l);
  const n = counts.reduce((a, b) => a + b, 0);
  const position = new Float32Array(3 * n);
  const radius = new Float32Array(n);
  let i = 0;
  let cumulative = 0;
  for (let l = levels - 1; l >= 0; --l) {
    cumulative += counts[l];
    const r = Math.sqrt((4 * Math.PI) / (cumulative * (Math.sqrt(3) / 2)));
    for (let j = 0; j < counts[l]; ++j, ++i) {
      const y = 1 - (2 * (i + 0.5)) / n;
      const s = Math.sqrt(1 - y * y);
      const phi = i * Math.PI * (3 - Math.sqrt(5));
      position.set([s * Math.cos(phi), y, s * Math.sin(phi)], 3 * i);
      radius[i] = r;
    }
  }
  return { position, radius, counts };
}

describe('prefix selection', () => {
  it('finds the first radius below the threshold by binary search', () => {
    const r = [5, 4, 4, 3, 2, 2, 1];
    expect(prefixLength(r, 4)).toBe(3);
    expect(prefixLength(r, 2)).toBe(6);
    expect(prefixLength(r, 0.5)).toBe(7);
    expect(prefixLength(r, 6)).toBe(0);
    expect(prefixLength([], 1)).toBe(0);
    expect(prefixLength(r, 3, 2, 4)).toBe(2); // within [4, 3, 2, 2]
  });

  it('agrees with a linear scan on random sorted arrays', () => {
    let seed = 7;
    const rnd = () => ((seed = (seed * 1103515245 + 12345) % 2 ** 31) / 2 ** 31);
    for (let trial = 0; trial < 50; ++trial) {
      const a = Array.from({ length: 1 + Math.floor(rnd() * 200) }, rnd).sort((x, y) => y - x);
      const t = rnd();
      expect(prefixLength(a, t)).toBe(a.filter((v) => v >= t).length);
    }
  });

  it('doubles the threshold radius when the distance doubles', () => {
    const f = focalLengthPx(45, 800);
    expect(radiusThreshold(0.5, 4, f) / radiusThreshold(0.5, 2, f)).toBeCloseTo(2, 10);
    expect(f).toBeCloseTo(800 / (2 * Math.tan(Math.PI / 8)), 6);
  });

  it('needs smaller points for a stipple when the maximum size or the tone grows', () => {
    const base = minRadiusPx(3, 4, 0.6, false);
    expect(minRadiusPx(6, 4, 0.6, false)).toBeCloseTo(2 * base, 10);
    expect(minRadiusPx(3, 4, 1, false)).toBeLessThan(base);
    expect(minRadiusPx(3, 4, 0.6, true)).toBeCloseTo(minRadiusPx(3, 4, 1, false), 10);
    // README: r_min = sqrt(a / ((√3/2) q T_max)).
    expect(base).toBeCloseTo(Math.sqrt((Math.PI * 9) / 4 / ((Math.sqrt(3) / 2) * 4 * 0.6)), 10);
  });

  it('sums the level counts from the coarsest level down to the asked one', () => {
    expect(prefixForLevel([100, 25, 6, 1], 2, 132)).toBe(7);
    expect(prefixForLevel([100, 25, 6, 1], 0, 132)).toBe(132);
    expect(prefixForLevel([100, 25, 6, 1], 9, 132)).toBe(0);
    expect(prefixForLevel([100, 25, 6, 1], 0, 50)).toBe(50);
  });

  it('derives the fade range from the level ratio and clamps it', () => {
    expect(fadeFromLevelCounts([768, 192, 48, 12])).toBeCloseTo(Math.pow(1020 / 12, 1 / 3), 10);
    expect(fadeFromLevelCounts([1000])).toBe(4);
    expect(fadeFromLevelCounts([1000000, 1])).toBe(8);
    expect(fadeFromLevelCounts([3, 2, 0])).toBeCloseTo(2.5, 10); // empty top level ignored
    expect(fadeFromLevelCounts([10, 20])).toBe(2); // clamped
  });
});

describe('chunks', () => {
  const h = sphereHierarchy(5);
  const layout = buildChunks(h.position, 4);
  const radii = Float32Array.from(layout.order, (i) => h.radius[i]);

  it('is a permutation that keeps hierarchy order inside every chunk', () => {
    const seen = new Uint8Array(h.radius.length);
    for (const i of layout.order) seen[i]++;
    expect(seen.every((c) => c === 1)).toBe(true);
    let covered = 0;
    for (const ch of layout.chunks) {
      covered += ch.count;
      for (let j = ch.start + 1; j < ch.start + ch.count; ++j) expect(layout.order[j]).toBeGreaterThan(layout.order[j - 1]);
      expect(isNonIncreasing(radii.subarray(ch.start, ch.start + ch.count))).toBe(true);
    }
    expect(covered).toBe(h.radius.length);
  });

  it('bounds every point of a chunk by its sphere', () => {
    for (const ch of layout.chunks)
      for (let j = ch.start; j < ch.start + ch.count; ++j) {
        const i = layout.order[j];
        const d = Math.hypot(h.position[3 * i] - ch.center[0], h.position[3 * i + 1] - ch.center[1], h.position[3 * i + 2] - ch.center[2]);
        expect(d).toBeLessThanOrEqual(ch.boundRadius + 1e-6);
      }
  });

  const view = (dist: number) => ({ eye: [0, 0, dist] as const, focalPx: focalLengthPx(45, 512), near: 0.01 });
  const rMin = minRadiusPx(3, 4, 0.6, false);

  it('draws more points when the camera comes closer, and never more than all', () => {
    let prev = 0;
    for (const d of [40, 20, 10, 5, 2.5, 1.5]) {
      const n = totalCount(selectRanges(layout, radii, view(d), rMin));
      expect(n).toBeGreaterThanOrEqual(prev);
      expect(n).toBeLessThanOrEqual(h.radius.length);
      prev = n;
    }
    expect(totalCount(selectRanges(layout, radii, view(40), rMin))).toBeLessThan(totalCount(selectRanges(layout, radii, view(2.5), rMin)));
  });

  it('gives each chunk exactly the points at or above its own threshold', () => {
    const v = view(3);
    for (const r of selectRanges(layout, radii, v, rMin)) {
      const ch = layout.chunks.find((c) => c.start === r.start)!;
      const depth = Math.max(Math.hypot(ch.center[0], ch.center[1], ch.center[2] - 3) - ch.boundRadius, v.near);
      const t = radiusThreshold(rMin, depth, v.focalPx);
      for (let j = r.start; j < r.start + r.count; ++j) expect(radii[j]).toBeGreaterThanOrEqual(t);
      if (r.count < ch.count) expect(radii[r.start + r.count]).toBeLessThan(t);
    }
  });

  it('skips chunks the visibility test rejects', () => {
    const all = selectRanges(layout, radii, view(3), rMin);
    const upper = selectRanges(layout, radii, { ...view(3), sphereVisible: (c, r) => c[1] + r > 0 }, rMin);
    expect(upper.length).toBeLessThan(all.length);
    expect(upper.length).toBeGreaterThan(0);
  });

  it('handles an empty hierarchy', () => {
    const empty = buildChunks(new Float32Array(0));
    expect(empty.chunks).toHaveLength(0);
    expect(selectRanges(empty, new Float32Array(0), view(3), rMin)).toHaveLength(0);
  });
});
