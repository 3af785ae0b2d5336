// Test data for the browser tests: icosphere meshes (OBJ text) and a perfectly nested, evenly
// spaced point hierarchy made of icosphere vertices (the 12 icosahedron corners, then each
// subdivision's new midpoints: 4x the points per level), encoded as real Draco files with the npm
// draco3d encoder and the attribute metadata names of proto/hierarchy-format.md.

export function icosphere(sub) {
  const t = (1 + Math.sqrt(5)) / 2;
  const pos = [];
  const add = (x, y, z) => {
    const l = Math.hypot(x, y, z);
    pos.push(x / l, y / l, z / l);
    return pos.length / 3 - 1;
  };
  for (const p of [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]) add(...p);
  let faces = [0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2, 10, 7, 6, 7, 1, 8,
    3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1];
  const born = [12]; // vertices existing after each subdivision
  for (let s = 0; s < sub; ++s) {
    const mid = new Map();
    const m = (a, b) => {
      const key = a < b ? a * 4194304 + b : b * 4194304 + a;
      let i = mid.get(key);
      if (i === undefined) {
        i = add(pos[3 * a] + pos[3 * b], pos[3 * a + 1] + pos[3 * b + 1], pos[3 * a + 2] + pos[3 * b + 2]);
        mid.set(key, i);
      }
      return i;
    };
    const next = new Array(faces.length * 4);
    for (let f = 0, o = 0; f < faces.length; f += 3) {
      const a = faces[f], b = faces[f + 1], c = faces[f + 2];
      const ab = m(a, b), bc = m(b, c), ca = m(c, a);
      next.splice(o, 12, a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca);
      o += 12;
    }
    faces = next;
    born.push(pos.length / 3);
  }
  return { position: Float32Array.from(pos), index: Uint32Array.from(faces), born };
}

export function objText(mesh) {
  const lines = [];
  for (let i = 0; i < mesh.position.length; i += 3) lines.push(`v ${mesh.position[i]} ${mesh.position[i + 1]} ${mesh.position[i + 2]}`);
  for (let i = 0; i < mesh.index.length; i += 3) lines.push(`f ${mesh.index[i] + 1} ${mesh.index[i + 1] + 1} ${mesh.index[i + 2] + 1}`);
  return lines.join('\n') + '\n';
}

const toBytes = (E, arr, len) => {
  const out = new Uint8Array(len);
  for (let i = 0; i < len; ++i) out[i] = arr.GetValue(i) & 255;
  return out;
};

// Hierarchy of the vertices of icosphere(sub): level = sub − (subdivision that created the
// vertex), radius = the icosphere edge length at that subdivision (its spacing).
export function encodeIcoHierarchy(E, sub) {
  const ico = icosphere(sub);
  const n = ico.born[sub];
  const level = new Int32Array(n);
  const radius = new Float32Array(n);
  let k = 0;
  for (let i = 0; i < n; ++i) {
    while (i >= ico.born[k]) ++k;
    level[i] = sub - k;
    radius[i] = 1.0515 / 2 ** k;
  }
  const position = ico.position.subarray(0, 3 * n);
  const levelCounts = [];
  for (let l = 0; l <= sub; ++l) levelCounts.push(ico.born[sub - l] - (sub - l > 0 ? ico.born[sub - l - 1] : 0));
  const encoder = new E.Encoder();
  const builder = new E.PointCloudBuilder();
  const pc = new E.PointCloud();
  const mb = new E.MetadataBuilder();
  const geo = new E.Metadata();
  mb.AddStringEntry(geo, 'format', 'stipple-hierarchy');
  builder.AddMetadata(pc, geo);
  const named = (id, name) => {
    const md = new E.Metadata();
    mb.AddStringEntry(md, 'name', name);
    builder.SetMetadataForAttribute(pc, id, md);
  };
  named(builder.AddFloatAttribute(pc, E.POSITION, n, 3, position), 'position');
  named(builder.AddFloatAttribute(pc, E.NORMAL, n, 3, position), 'normal');
  named(builder.AddFloatAttribute(pc, E.GENERIC, n, 1, radius), 'radius');
  named(builder.AddInt32Attribute(pc, E.GENERIC, n, 1, level), 'level');
  named(builder.AddInt32Attribute(pc, E.GENERIC, n, 1, new Int32Array(n)), 'face');
  named(builder.AddFloatAttribute(pc, E.GENERIC, n, 2, new Float32Array(2 * n)), 'uv');
  encoder.SetEncodingMethod(E.MESH_SEQUENTIAL_ENCODING); // sequential: keeps the point order
  encoder.SetAttributeQuantization(E.POSITION, 16);
  const out = new E.DracoInt8Array();
  const len = encoder.EncodePointCloudToDracoBuffer(pc, false, out);
  const bytes = toBytes(E, out, len);
  for (const o of [out, pc, builder, encoder, mb]) E.destroy(o);
  return { bytes, count: n, levelCounts };
}

export function encodeMesh(E, mesh) {
  const encoder = new E.Encoder();
  const builder = new E.MeshBuilder();
  const m = new E.Mesh();
  builder.AddFacesToMesh(m, mesh.index.length / 3, mesh.index);
  builder.AddFloatAttributeToMesh(m, E.POSITION, mesh.position.length / 3, 3, mesh.position);
  encoder.SetEncodingMethod(E.MESH_SEQUENTIAL_ENCODING);
  const out = new E.DracoInt8Array();
  const len = encoder.EncodeMeshToDracoBuffer(m, out);
  const bytes = toBytes(E, out, len);
  for (const o of [out, m, builder, encoder]) E.destroy(o);
  return bytes;
}

// Unit cube centred at the origin, 12 triangles (for the sharp-edge lines).
export function cubeObj() {
  const v = [[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1], [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]];
  const q = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [0, 4, 7, 3]];
  const f = q.flatMap(([a, b, c, d]) => [[a, b, c], [a, c, d]]);
  return v.map((p) => `v ${p.join(' ')}`).join('\n') + '\n' + f.map((t) => `f ${t.map((i) => i + 1).join(' ')}`).join('\n') + '\n';
}
