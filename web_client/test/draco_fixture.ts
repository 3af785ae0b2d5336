// Builds real Draco files with the npm draco3d encoder (test support): a point hierarchy with the
// attribute metadata names of proto/hierarchy-format.md, and a triangle mesh.
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
// eslint-disable-next-line @typescript-eslint/no-explicit-any
type M = any;

let enc: Promise<M> | null = null;
let dec: Promise<M> | null = null;
export function encoderModule(): Promise<M> {
  enc ??= require('draco3d').createEncoderModule({});
  return enc!;
}
export function decoderModule(): Promise<M> {
  dec ??= require('draco3d').createDecoderModule({});
  return dec!;
}

export interface FixtureHierarchy {
  position: Float32Array;
  normal: Float32Array;
  radius: Float32Array;
  level: Int32Array;
  face: Int32Array;
  uv: Float32Array;
}

// Golden-spiral points on the unit sphere in nested levels (each 4x the previous), radius from the
// level spacing, sorted largest first.
export function sphereFixture(levels = 4, top = 12): FixtureHierarchy {
  const counts: number[] = [];
  for (let k = 0; k < levels; ++k) counts.push(top * 4 ** k);
  const n = counts.reduce((a, b) => a + b, 0);
  const f: FixtureHierarchy = {
    position: new Float32Array(3 * n),
    normal: new Float32Array(3 * n),
    radius: new Float32Array(n),
    level: new Int32Array(n),
    face: new Int32Array(n),
    uv: new Float32Array(2 * n),
  };
  let i = 0;
  let cumulative = 0;
  for (let k = 0; k < levels; ++k) {
    cumulative += counts[k];
    const r = Math.sqrt((4 * Math.PI) / (cumulative * (Math.sqrt(3) / 2)));
    for (let j = 0; j < counts[k]; ++j, ++i) {
      // Each level is its own golden spiral (turned by the level), so every level covers the sphere.
      const y = 1 - (2 * (j + 0.5)) / counts[k];
      const s = Math.sqrt(1 - y * y);
      const phi = j * Math.PI * (3 - Math.sqrt(5)) + 1.7 * k;
      const p = [s * Math.cos(phi), y, s * Math.sin(phi)];
      f.position.set(p, 3 * i);
      f.normal.set(p, 3 * i);
      f.radius[i] = r;
      f.level[i] = levels - 1 - k;
      f.face[i] = i % 80;
      f.uv.set([((i * 7) % 10) / 20, ((i * 3) % 10) / 20], 2 * i);
    }
  }
  return f;
}

export async function encodeHierarchy(h: FixtureHierarchy, extraMeta: Record<string, string> = {}, levelCounts?: number[]): Promise<Uint8Array> {
  const E = await encoderModule();
  const encoder = new E.Encoder();
  const builder = new E.PointCloudBuilder();
  const pc = new E.PointCloud();
  const n = h.radius.length;
  // Geometry metadata before attribute metadata (Draco 1.5 loses names otherwise).
  const mb = new E.MetadataBuilder();
  const geo = new E.Metadata();
  mb.AddStringEntry(geo, 'format', 'stipple-hierarchy');
  for (const [k, v] of Object.entries(extraMeta)) mb.AddStringEntry(geo, k, v);
  mb.AddIntEntry(geo, 'version', 1);
  mb.AddIntEntry(geo, 'point_count', h.radius.length);
  if (levelCounts) mb.AddIntEntryArray(geo, 'level_counts', Int32Array.from(levelCounts), levelCounts.length);
  builder.AddMetadata(pc, geo);
  const named = (id: number, name: string) => {
    const md = new E.Metadata();
    mb.AddStringEntry(md, 'name', name);
    builder.SetMetadataForAttribute(pc, id, md);
  };
  named(builder.AddFloatAttribute(pc, E.POSITION, n, 3, h.position), 'position');
  named(builder.AddFloatAttribute(pc, E.NORMAL, n, 3, h.normal), 'normal');
  named(builder.AddFloatAttribute(pc, E.GENERIC, n, 1, h.radius), 'radius');
  named(builder.AddInt32Attribute(pc, E.GENERIC, n, 1, h.level), 'level');
  named(builder.AddInt32Attribute(pc, E.GENERIC, n, 1, h.face), 'face');
  named(builder.AddFloatAttribute(pc, E.GENERIC, n, 2, h.uv), 'uv');
  encoder.SetEncodingMethod(E.MESH_SEQUENTIAL_ENCODING); // 0 = sequential: keeps point order
  const out = new E.DracoInt8Array();
  const len = encoder.EncodePointCloudToDracoBuffer(pc, false, out);
  const bytes = new Uint8Array(len);
  for (let i = 0; i < len; ++i) bytes[i] = out.GetValue(i) & 255;
  for (const o of [out, pc, builder, encoder, mb]) E.destroy(o);
  return bytes;
}

export async function encodeMesh(position: Float32Array, index: Uint32Array): Promise<Uint8Array> {
  const E = await encoderModule();
  const encoder = new E.Encoder();
  const builder = new E.MeshBuilder();
  const mesh = new E.Mesh();
  builder.AddFacesToMesh(mesh, index.length / 3, index);
  builder.AddFloatAttributeToMesh(mesh, E.POSITION, position.length / 3, 3, position);
  encoder.SetEncodingMethod(E.MESH_SEQUENTIAL_ENCODING);
  const out = new E.DracoInt8Array();
  const len = encoder.EncodeMeshToDracoBuffer(mesh, out);
  const bytes = new Uint8Array(len);
  for (let i = 0; i < len; ++i) bytes[i] = out.GetValue(i) & 255;
  for (const o of [out, mesh, builder, encoder]) E.destroy(o);
  return bytes;
}

// Icosphere triangles (unit radius), `sub` subdivisions of the icosahedron.
export function icosphere(sub: number): { position: Float32Array; index: Uint32Array } {
  const t = (1 + Math.sqrt(5)) / 2;
  let verts: number[][] = [
    [-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1],
  ].map((v) => {
    const l = Math.hypot(v[0], v[1], v[2]);
    return [v[0] / l, v[1] / l, v[2] / l];
  });
  let faces = [
    [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
    [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
  ];
  for (let s = 0; s < sub; ++s) {
    const mid = new Map<string, number>();
    const m = (a: number, b: number) => {
      const key = a < b ? `${a},${b}` : `${b},${a}`;
      let i = mid.get(key);
      if (i === undefined) {
        const p = [0, 1, 2].map((k) => (verts[a][k] + verts[b][k]) / 2);
        const l = Math.hypot(p[0], p[1], p[2]);
        verts = [...verts, [p[0] / l, p[1] / l, p[2] / l]];
        i = verts.length - 1;
        mid.set(key, i);
      }
      return i;
    };
    faces = faces.flatMap(([a, b, c]) => {
      const ab = m(a, b), bc = m(b, c), ca = m(c, a);
      return [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]];
    });
  }
  return { position: Float32Array.from(verts.flat()), index: Uint32Array.from(faces.flat()) };
}
