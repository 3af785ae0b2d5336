import { describe, expect, it } from 'vitest';
import {
  defaultCamera,
  defaultViewerSettings,
  meshFormatOf,
  parseCamera,
  parseJobOptions,
  parseRoute,
  parseViewerSettings,
  serializeViewState,
} from '../src/options';

describe('job options', () => {
  it('accepts whole numbers in range, with separators', () => {
    expect(parseJobOptions({ points: '20,000', seed: '7' })).toEqual({ ok: true, value: { points: 20000, seed: 7 } });
    expect(parseJobOptions({ points: '100', seed: '' })).toEqual({ ok: true, value: { points: 100, seed: 1 } });
    expect(parseJobOptions({ points: ' 1_000_000 ', seed: '0' })).toEqual({ ok: true, value: { points: 1000000, seed: 0 } });
  });

  it('rejects out-of-range, fractional and non-numeric points with a message naming the field', () => {
    for (const points of ['99', '20000001', '1.5', '-5', 'abc', '', '1e5']) {
      const r = parseJobOptions({ points, seed: '1' });
      expect(r.ok).toBe(false);
      if (!r.ok) expect(r.error).toMatch(/Target points/);
    }
  });

  it('rejects seeds that are negative or beyond exact JSON numbers', () => {
    for (const seed of ['-1', '9007199254740992', 'x1']) {
      const r = parseJobOptions({ points: '1000', seed });
      expect(r.ok).toBe(false);
      if (!r.ok) expect(r.error).toMatch(/Seed/);
    }
  });

  it('recognises mesh formats by extension and names a bad file', () => {
    expect(meshFormatOf('Bunny.OBJ')).toEqual({ ok: true, value: 'obj' });
    expect(meshFormatOf('a.b.stl')).toEqual({ ok: true, value: 'stl' });
    const bad = meshFormatOf('notes.txt');
    expect(bad.ok).toBe(false);
    if (!bad.ok) expect(bad.error).toContain('notes.txt');
    expect(meshFormatOf('noext').ok).toBe(false);
  });
});

describe('routes', () => {
  it('maps hashes to pages', () => {
    expect(parseRoute('')).toEqual({ page: 'upload' });
    expect(parseRoute('#/')).toEqual({ page: 'upload' });
    expect(parseRoute('#/jobs')).toEqual({ page: 'jobs' });
    const v = parseRoute('#/jobs/abc123?az=10&sil=1');
    expect(v.page).toBe('viewer');
    if (v.page === 'viewer') {
      expect(v.id).toBe('abc123');
      expect(v.query.get('az')).toBe('10');
    }
    expect(parseRoute('#/jobs/../../etc').page).toBe('notfound');
    expect(parseRoute('#/other').page).toBe('notfound');
  });
});

describe('viewer state in the URL', () => {
  it('uses defaults for an empty or malformed query', () => {
    expect(parseViewerSettings(new URLSearchParams(''))).toEqual(defaultViewerSettings);
    const s = parseViewerSettings(new URLSearchParams('size=abc&ink=zzz&layer=weird&sat='));
    expect(s).toEqual(defaultViewerSettings);
    expect(parseCamera(new URLSearchParams('az=x'))).toEqual(defaultCamera);
  });

  it('clamps numbers to their ranges and wraps the azimuth', () => {
    const s = parseViewerSettings(new URLSearchParams('size=1000&sat=-1&dark=0'));
    expect(s.maxSize).toBe(32);
    expect(s.saturation).toBe(0);
    expect(s.darkness).toBe(0.2);
    const c = parseCamera(new URLSearchParams('az=370&el=120&dist=0'));
    expect(c.azimuth).toBeCloseTo(10, 10);
    expect(c.elevation).toBe(89);
    expect(c.distance).toBe(0.05);
  });

  it('round-trips settings and camera through the query string', () => {
    const s = { ...defaultViewerSettings, silhouettes: true, edges: true, maxSize: 6, stippleColor: '#102030', layer: 'transparent' as const };
    const c = { azimuth: -45, elevation: 12.5, distance: 1.75 };
    const q = new URLSearchParams(serializeViewState(s, c));
    expect(parseViewerSettings(q)).toEqual(s);
    expect(parseCamera(q)).toEqual(c);
  });

  it('writes only non-default settings', () => {
    const q = new URLSearchParams(serializeViewState(defaultViewerSettings, defaultCamera));
    expect([...q.keys()].sort()).toEqual(['az', 'dist', 'el']);
  });
});
