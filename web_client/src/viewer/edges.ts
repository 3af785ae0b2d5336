// Sharp-edge extraction for the edge lines (proto/shaders/README.md, "Sharp edges"): the mesh
// edges whose dihedral angle exceeds a threshold, plus boundary edges. Vertices are welded by
// exact position first, so files that split vertices per face (STL) still find their neighbours.

// Returns vertex index pairs (into `position`), 2 per edge, in first-seen order (deterministic).
export function sharpEdges(position: Float32Array, index: Uint32Array, angleDeg: number): Uint32Array {
  const nv = position.length / 3;
  const nt = Math.floor(index.length / 3);
  // Weld: canonical vertex per exact position.
  const canon = new Uint32Array(nv);
  const byPos = new Map<string, number>();
  for (let v = 0; v < nv; ++v) {
    const key = `${position[3 * v]},${position[3 * v + 1]},${position[3 * v + 2]}`;
    const c = byPos.get(key);
    if (c === undefined) {
      byPos.set(key, v);
      canon[v] = v;
    } else canon[v] = c;
  }
  const normals = new Float32Array(3 * nt);
  for (let t = 0; t < nt; ++t) {
    const a = 3 * index[3 * t];
    const b = 3 * index[3 * t + 1];
    const c = 3 * index[3 * t + 2];
    const ux = position[b] - position[a], uy = position[b + 1] - position[a + 1], uz = position[b + 2] - position[a + 2];
    const wx = position[c] - position[a], wy = position[c + 1] - position[a + 1], wz = position[c + 2] - position[a + 2];
    const nx = uy * wz - uz * wy, ny = uz * wx - ux * wz, nz = ux * wy - uy * wx;
    const len = Math.hypot(nx, ny, nz) || 1;
    normals.set([nx / len, ny / len, nz / len], 3 * t);
  }
  // Edge → first triangle, and whether it is sharp; an edge shared by more than 2 faces is drawn.
  const edges = new Map<number, { t: number; n: number; a: number; b: number; sharp: boolean }>();
  const cosMax = Math.cos((angleDeg * Math.PI) / 180);
  for (let t = 0; t < nt; ++t) {
    for (let k = 0; k < 3; ++k) {
      const a = index[3 * t + k];
      const b = index[3 * t + ((k + 1) % 3)];
      const ca = canon[a];
      const cb = canon[b];
      if (ca === cb) continue; // degenerate edge
      const key = Math.min(ca, cb) * nv + Math.max(ca, cb);
      const e = edges.get(key);
      if (!e) {
        edges.set(key, { t, n: 1, a, b, sharp: false });
        continue;
      }
      e.n++;
      const d = normals[3 * e.t] * normals[3 * t] + normals[3 * e.t + 1] * normals[3 * t + 1] + normals[3 * e.t + 2] * normals[3 * t + 2];
      if (d < cosMax) e.sharp = true;
    }
  }
  const out: number[] = [];
  for (const e of edges.values()) if (e.n === 1 || e.n > 2 || e.sharp) out.push(e.a, e.b);
  return Uint32Array.from(out);
}
