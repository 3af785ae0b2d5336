// Issue 11 in the web client: the optional albedo/colour attributes of a hierarchy.drc written by
// the C++ CLI from a vertex-coloured OBJ, decoded by our decoder and compared with hierarchy.ply of
// the same build; the colour settings in the URL; the chunk-order copy the renderer uploads.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import { decodeHierarchy } from '../src/draco/decode';
import { colourInChunkOrder, parseColourSettings, serializeColourSettings, toneUniform } from '../src/viewer/colour';
import { decoderModule } from './draco_fixture';

const cli = process.env.STIPPLE_CLI ?? resolve(__dirname, '../../build/worker/stipple');
const haveCli = existsSync(cli);
const dir = mkdtempSync(join(tmpdir(), 'stipple-colour-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

// An octahedron whose vertices with x < 0 are black and the others white.
function colouredObj(): string {
  const v = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]];
  const f = [[1, 3, 5], [3, 2, 5], [2, 4, 5], [4, 1, 5], [3, 1, 6], [2, 3, 6], [4, 2, 6], [1, 4, 6]];
  const lines = v.map((p) => `v ${p.join(' ')} ${p[0] < 0 ? '0 0 0' : '1 1 1'}`);
  return lines.concat(f.map((t) => `f ${t.join(' ')}`)).join('\n') + '\n';
}

// The trailing uchar albedo/red/green/blue of hierarchy.ply (proto/hierarchy-format.md).
function plyColour(bytes: Buffer): { albedo: number[]; colour: number[] } {
  const end = bytes.indexOf('end_header\n');
  const header = bytes.subarray(0, end).toString('latin1');
  expect(header).toMatch(/property uchar albedo\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n?$/);
  const count = Number(/element vertex (\d+)/.exec(header)![1]);
  const body = bytes.subarray(end + 'end_header\n'.length);
  expect(body.length).toBe(count * 48);
  const albedo: number[] = [];
  const colour: number[] = [];
  for (let i = 0; i < count; ++i) {
    albedo.push(body[i * 48 + 44]);
    colour.push(body[i * 48 + 45], body[i * 48 + 46], body[i * 48 + 47]);
  }
  return { albedo, colour };
}

describe.skipIf(!haveCli)('colour attributes from the C++ CLI', () => {
  it('decodes albedo and colour exactly as hierarchy.ply stores them', async () => {
    writeFileSync(join(dir, 'c.obj'), colouredObj());
    execFileSync(cli, ['build', join(dir, 'c.obj'), '-o', join(dir, 'out'), '--points', '2000', '--seed', '4']);
    const M = await decoderModule();
    const h = decodeHierarchy(M, new Uint8Array(readFileSync(join(dir, 'out', 'hierarchy.drc'))));
    const ply = plyColour(readFileSync(join(dir, 'out', 'hierarchy.ply')));
    expect(h.albedo).toBeDefined();
    expect(Array.from(h.albedo!)).toEqual(ply.albedo);
    expect(Array.from(h.colour!)).toEqual(ply.colour);
    // Far from x = 0 the paint is pure: black on the -x side, white on the +x side.
    for (let i = 0; i < h.count; ++i) {
      const x = h.position[3 * i];
      if (x < -0.9) expect(h.albedo![i]).toBeLessThan(40);
      if (x > 0.9) expect(h.albedo![i]).toBeGreaterThan(215);
    }
  });
});

describe('colour settings and buffers', () => {
  it('round-trips the tone and ink settings through the URL and ignores junk', () => {
    const q = new URLSearchParams();
    serializeColourSettings({ tone: 'colour', inkFromColour: true }, q);
    expect(parseColourSettings(q)).toEqual({ tone: 'colour', inkFromColour: true });
    expect(parseColourSettings(new URLSearchParams('tone=paint&inkc=2'))).toEqual({ tone: 'auto', inkFromColour: false });
    const empty = new URLSearchParams();
    serializeColourSettings({ tone: 'auto', inkFromColour: false }, empty);
    expect(empty.toString()).toBe('');
  });

  it('maps the tone modes to u_tone, automatic by the presence of colour', () => {
    expect(toneUniform({ tone: 'auto', inkFromColour: false }, true)).toBe(2);
    expect(toneUniform({ tone: 'auto', inkFromColour: false }, false)).toBe(0);
    expect(toneUniform({ tone: 'colour', inkFromColour: false }, false)).toBe(1);
    expect(toneUniform({ tone: 'lighting', inkFromColour: false }, true)).toBe(0);
  });

  it('reorders albedo and colour into chunk order, white without colour', () => {
    expect(colourInChunkOrder(undefined, undefined, [0, 1])).toBeNull();
    const r = colourInChunkOrder(new Uint8Array([10, 20, 30]), new Uint8Array([1, 2, 3, 4, 5, 6, 7, 8, 9]), [2, 0, 1])!;
    expect(Array.from(r.albedo)).toEqual([30, 10, 20]);
    expect(Array.from(r.colour)).toEqual([7, 8, 9, 1, 2, 3, 4, 5, 6]);
    const grey = colourInChunkOrder(new Uint8Array([5]), undefined, [0])!;
    expect(Array.from(grey.colour)).toEqual([255, 255, 255]);
  });
});
