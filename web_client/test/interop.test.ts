// Issue #3 interop: hierarchy.drc written by the C++ CLI (`stipple build`) decoded with the npm
// draco3d decoder through the web client's own decoding code (attributes by metadata name),
// compared point by point with hierarchy.ply from the same build. Skips when the CLI is not built.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import { decodeHierarchy, decodeMesh } from '../src/draco/decode';
import { decoderModule, icosphere } from './draco_fixture';

const cli = process.env.STIPPLE_CLI ?? resolve(__dirname, '../../build/worker/stipple');
const haveCli = existsSync(cli);
if (!haveCli) console.warn(`interop test skipped: no stipple CLI at ${cli} (set STIPPLE_CLI or build target stipple)`);

interface PlyHierarchy {
  count: number;
  position: Float32Array;
  normal: Float32Array;
  radius: Float32Array;
  level: Int32Array;
  face: Int32Array;
  uv: Float32Array;
}

// Binary little-endian PLY with the exact property list of proto/format/hierarchy_ply.h.
function readHierarchyPly(bytes: Buffer): PlyHierarchy {
  const end = bytes.indexOf('end_header\n');
  if (end < 0) throw new Error('hierarchy.ply: no end_header');
  const header = bytes.subarray(0, end).toString('latin1');
  expect(header).toMatch(/format binary_little_endian 1\.0/);
  const props = [...header.matchAll(/^property (\w+) (\w+)$/gm)].map((m) => `${m[1]} ${m[2]}`);
  expect(props).toEqual(['float x', 'float y', 'float z', 'float nx', 'float ny', 'float nz', 'float radius', 'int level', 'int face', 'float u', 'float v']);
  const count = Number(/element vertex (\d+)/.exec(header)![1]);
  const body = bytes.subarray(end + 'end_header\n'.length);
  expect(body.length).toBe(count * 44);
  const dv = new DataView(body.buffer, body.byteOffset, body.byteLength);
  const h: PlyHierarchy = {
    count,
    position: new Float32Array(3 * count),
    normal: new Float32Array(3 * count),
    radius: new Float32Array(count),
    level: new Int32Array(count),
    face: new Int32Array(count),
    uv: new Float32Array(2 * count),
  };
  for (let i = 0; i < count; ++i) {
    const o = 44 * i;
    for (let k = 0; k < 3; ++k) {
      h.position[3 * i + k] = dv.getFloat32(o + 4 * k, true);
      h.normal[3 * i + k] = dv.getFloat32(o + 12 + 4 * k, true);
    }
    h.radius[i] = dv.getFloat32(o + 24, true);
    h.level[i] = dv.getInt32(o + 28, true);
    h.face[i] = dv.getInt32(o + 32, true);
    h.uv[2 * i] = dv.getFloat32(o + 36, true);
    h.uv[2 * i + 1] = dv.getFloat32(o + 40, true);
  }
  return h;
}

function writeObj(path: string, s: { position: Float32Array; index: Uint32Array }) {
  const lines: string[] = [];
  for (let i = 0; i < s.position.length; i += 3) lines.push(`v ${s.position[i]} ${s.position[i + 1]} ${s.position[i + 2]}`);
  for (let i = 0; i < s.index.length; i += 3) lines.push(`f ${s.index[i] + 1} ${s.index[i + 1] + 1} ${s.index[i + 2] + 1}`);
  writeFileSync(path, lines.join('\n') + '\n');
}

describe.skipIf(!haveCli)('hierarchy.drc from `stipple build` read with draco3d (issue #3)', () => {
  const dir = mkdtempSync(join(tmpdir(), 'stipple-interop-'));
  afterAll(() => rmSync(dir, { recursive: true, force: true }));

  it('decodes every attribute by metadata name, equal to hierarchy.ply within the format bounds', async () => {
    const mesh = icosphere(3);
    writeObj(join(dir, 'sphere.obj'), mesh);
    execFileSync(cli, ['build', join(dir, 'sphere.obj'), '-o', join(dir, 'out'), '--points', '3000', '--seed', '3'], { stdio: 'pipe', timeout: 120000 });
    const M = await decoderModule();
    const drc = decodeHierarchy(M, readFileSync(join(dir, 'out', 'hierarchy.drc')));
    const ply = readHierarchyPly(readFileSync(join(dir, 'out', 'hierarchy.ply')));

    expect(drc.count).toBe(ply.count);
    expect(drc.count).toBeGreaterThan(1000);
    expect(drc.sorted).toBe(true);
    // radius, level, face are exact at any quantization (proto/hierarchy-format.md).
    expect(Array.from(drc.radius)).toEqual(Array.from(ply.radius));
    expect(Array.from(drc.level)).toEqual(Array.from(ply.level));
    expect(Array.from(drc.face)).toEqual(Array.from(ply.face));
    let maxPos = 0;
    let maxNrm = 0;
    let maxUv = 0;
    for (let i = 0; i < 3 * drc.count; ++i) {
      maxPos = Math.max(maxPos, Math.abs(drc.position[i] - ply.position[i]));
      maxNrm = Math.max(maxNrm, Math.abs(drc.normal[i] - ply.normal[i]));
    }
    for (let i = 0; i < 2 * drc.count; ++i) maxUv = Math.max(maxUv, Math.abs(drc.uv[i] - ply.uv[i]));
    // The sphere's bounding box is 2 wide: positions within 1e-3 of it, unit normals within 0.02.
    expect(maxPos).toBeLessThan(2e-3);
    expect(maxNrm).toBeLessThan(0.02);
    expect(maxUv).toBeLessThan(2e-3);
    // Per-level counts in the file metadata match the points (checked inside decodeHierarchy).
    expect(drc.levelCounts.reduce((a, b) => a + b, 0)).toBe(drc.count);
    expect(drc.metadata.format).toBe('stipple-hierarchy');
    expect(drc.metadata.version).toBe(1);
    expect(drc.metadata.point_count).toBe(drc.count);
    expect(drc.metadata.level_counts).toEqual(drc.levelCounts);
    expect(drc.metadata.seed).toBe('3');
    expect(JSON.parse(String(drc.metadata.options_json))).toMatchObject({ points: 3000, seed: 3 });
    expect(drc.metadata.surface_area as number).toBeCloseTo(4 * Math.PI, 0);
    expect(drc.metadata.bbox_max_x as number).toBeCloseTo(1, 2);

    // mesh.drc keeps the input triangles in order: point i lies on its face at its barycentrics.
    const m = decodeMesh(M, readFileSync(join(dir, 'out', 'mesh.drc')));
    expect(m.index.length / 3).toBe(mesh.index.length / 3);
    let maxOff = 0;
    for (let i = 0; i < drc.count; i += 7) {
      const f = drc.face[i];
      const [u, v] = [drc.uv[2 * i], drc.uv[2 * i + 1]];
      for (let k = 0; k < 3; ++k) {
        const a = m.position[3 * m.index[3 * f] + k];
        const b = m.position[3 * m.index[3 * f + 1] + k];
        const c = m.position[3 * m.index[3 * f + 2] + k];
        maxOff = Math.max(maxOff, Math.abs((1 - u - v) * a + u * b + v * c - drc.position[3 * i + k]));
      }
    }
    expect(maxOff).toBeLessThan(5e-3);
  });
});
