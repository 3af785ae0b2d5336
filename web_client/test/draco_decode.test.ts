import { describe, expect, it } from 'vitest';
import { DecodeError, decodeHierarchy, decodeMesh } from '../src/draco/decode';
import { decoderModule, encodeHierarchy, encodeMesh, icosphere, sphereFixture } from './draco_fixture';

describe('Draco decoding (real draco3d encoder and decoder)', () => {
  it('reads every hierarchy attribute by its metadata name, in file order', async () => {
    const M = await decoderModule();
    const f = sphereFixture(4);
    const bytes = await encodeHierarchy(f, { seed: '18446744073709551615' }, [768, 192, 48, 12]);
    const h = decodeHierarchy(M, bytes);
    expect(h.count).toBe(f.radius.length);
    expect(Array.from(h.radius)).toEqual(Array.from(f.radius));
    expect(Array.from(h.level)).toEqual(Array.from(f.level));
    expect(Array.from(h.face)).toEqual(Array.from(f.face));
    for (let i = 0; i < f.position.length; ++i) expect(h.position[i]).toBeCloseTo(f.position[i], 5);
    for (let i = 0; i < f.uv.length; ++i) expect(h.uv[i]).toBeCloseTo(f.uv[i], 5);
    expect(h.levelCounts).toEqual([768, 192, 48, 12]);
    expect(h.sorted).toBe(true);
    expect(h.metadata.format).toBe('stipple-hierarchy');
    expect(h.metadata.version).toBe(1);
    expect(h.metadata.point_count).toBe(f.radius.length);
    expect(h.metadata.level_counts).toEqual([768, 192, 48, 12]);
    expect(h.metadata.seed).toBe('18446744073709551615');
    for (let k = 0; k < 3; ++k) {
      expect(h.bboxMin[k]).toBeGreaterThanOrEqual(-1.0001);
      expect(h.bboxMax[k]).toBeLessThanOrEqual(1.0001);
    }
  });

  it('rejects level_counts metadata that disagrees with the points', async () => {
    const M = await decoderModule();
    const bytes = await encodeHierarchy(sphereFixture(3), {}, [1, 2, 3]);
    expect(() => decodeHierarchy(M, bytes, 'x.drc')).toThrow(/x.drc: level_counts/);
  });

  it('rejects every truncation of a file with a DecodeError naming the file, never a crash', async () => {
    const M = await decoderModule();
    const bytes = await encodeHierarchy(sphereFixture(2));
    let threw = 0;
    for (let len = 0; len < bytes.length; len += Math.max(1, Math.floor(bytes.length / 60))) {
      try {
        decodeHierarchy(M, bytes.subarray(0, len), 'cut.drc');
      } catch (e) {
        expect(e).toBeInstanceOf(DecodeError);
        expect((e as Error).message).toMatch(/^cut\.drc: /);
        threw++;
      }
    }
    expect(threw).toBeGreaterThan(50);
  });

  it('rejects a mesh given as hierarchy and a point cloud given as mesh', async () => {
    const M = await decoderModule();
    const s = icosphere(1);
    const mesh = await encodeMesh(s.position, s.index);
    expect(() => decodeHierarchy(M, mesh)).toThrow(/not a Draco point cloud/);
    const cloud = await encodeHierarchy(sphereFixture(1));
    expect(() => decodeMesh(M, cloud)).toThrow(/not a Draco triangle mesh/);
  });

  it('decodes a mesh with its triangles in input order', async () => {
    const M = await decoderModule();
    const s = icosphere(2);
    const m = decodeMesh(M, await encodeMesh(s.position, s.index));
    expect(m.index.length).toBe(s.index.length);
    // Same triangles in the same order (vertex ids may be renumbered: compare positions).
    for (let t = 0; t < s.index.length; ++t)
      for (let k = 0; k < 3; ++k) expect(m.position[3 * m.index[t] + k]).toBeCloseTo(s.position[3 * s.index[t] + k], 4);
  });
});
