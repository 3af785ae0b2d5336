// Issue 13: the spatial chunks inside a streamed tile (tiles/chunks.ts): the regrouping keeps
// every point and the hierarchy order inside each chunk, and a frame leaves out only points that
// cannot put ink on the picture (checked point by point against stipple.vert's rule).
import * as THREE from 'three';
import { describe, expect, it } from 'vitest';
import { minRadiusPx, prefixLength, radiusThreshold } from '../src/lod';
import { chunkBackFacing, chunkDrawRanges, chunkTile, CHUNK_STRIDE, noCull, type ChunkView } from '../src/tiles/chunks';
import type { DecodedTile } from '../src/tiles/decode_tile';

// n golden-spiral points on the unit sphere (normals outwards), radii non-increasing.
function sphereTile(n: number, r0 = 0.02): DecodedTile {
  const position = new Float32Array(3 * n);
  const radius = new Float32Array(n);
  for (let i = 0; i < n; ++i) {
    const z = 1 - (2 * (i + 0.5)) / n;
    const s = Math.sqrt(1 - z * z);
    const a = i * Math.PI * (3 - Math.sqrt(5));
    position.set([s * Math.cos(a), s * Math.sin(a), z], 3 * i);
    radius[i] = r0 * (1 - (0.2 * i) / n);
  }
  return { count: n, position, normal: position.slice(), radius, level: new Int32Array(n), albedo: Uint8Array.from({ length: n }, (_, i) => i % 251) };
}

describe('tile chunks', () => {
  it('regroup every point once into chunks of at most the chunk size, each in hierarchy order', () => {
    const t = sphereTile(5000);
    const c = chunkTile(t, 128);
    expect(c.chunks.start.length).toBeGreaterThanOrEqual(40);
    const seen = new Set<number>();
    for (let k = 0; k < c.chunks.start.length; ++k) {
      const [s, n] = [c.chunks.start[k], c.chunks.count[k]];
      expect(n).toBeGreaterThan(0);
      expect(n).toBeLessThanOrEqual(128);
      if (k > 0) expect(s).toBe(c.chunks.start[k - 1] + c.chunks.count[k - 1]);
      const d = c.chunks.data.subarray(CHUNK_STRIDE * k, CHUNK_STRIDE * (k + 1));
      for (let j = s; j < s + n; ++j) {
        if (j > s) expect(c.radius[j]).toBeLessThanOrEqual(c.radius[j - 1]);
        for (let a = 0; a < 3; ++a) {
          expect(c.position[3 * j + a]).toBeGreaterThanOrEqual(d[a]);
          expect(c.position[3 * j + a]).toBeLessThanOrEqual(d[3 + a]);
        }
        const cos = c.normal[3 * j] * d[6] + c.normal[3 * j + 1] * d[7] + c.normal[3 * j + 2] * d[8];
        expect(cos).toBeGreaterThanOrEqual(d[9] - 1e-6);
        // The same point as in the input (found by its albedo and radius).
        const i = t.radius.indexOf(c.radius[j]);
        expect(c.albedo![j]).toBe(t.albedo![i]);
        seen.add(i);
      }
    }
    expect(seen.size).toBe(5000);
    expect(chunkTile(t, 128).position).toEqual(c.position); // deterministic
  });

  it('calls a chunk back-facing only when the eye sees none of its points from the front', () => {
    const c = chunkTile(sphereTile(2000), 64);
    let back = 0;
    for (let k = 0; k < c.chunks.start.length; ++k) {
      const o = CHUNK_STRIDE * k;
      for (const eye of [[0, 0, 3], [3, 0, 0], [0, -1.5, 0]] as [number, number, number][]) {
        const b = chunkBackFacing(c.chunks.data, o, eye);
        for (let j = c.chunks.start[k]; b && j < c.chunks.start[k] + c.chunks.count[k]; ++j) {
          const p = [0, 1, 2].map((a) => c.position[3 * j + a]);
          const toEye = eye.map((e, a) => e - p[a]);
          expect(toEye[0] * c.normal[3 * j] + toEye[1] * c.normal[3 * j + 1] + toEye[2] * c.normal[3 * j + 2]).toBeLessThan(0);
        }
        if (b) back++;
      }
    }
    expect(back).toBeGreaterThan(0.3 * 3 * c.chunks.start.length); // a far eye sees about half the sphere
  });

  it('leaves out only points that cannot ink the picture, and far fewer of them close up', () => {
    const t = chunkTile(sphereTile(8000, 0.004), 128);
    const [W, H, maxSize, fade, saturation] = [400, 300, 3, 4, 0.6];
    const rMinPx = minRadiusPx(maxSize, fade, saturation, false);
    for (const [eye, look] of [[[0, 0, 4], [0, 0, 0]], [[0.3, 0.2, 1.3], [0, 0, 1]], [[0, 1.25, 0.2], [0, 1, 0]]] as [number, number, number][][]) {
      const cam = new THREE.PerspectiveCamera(35, W / H, 0.05, 10);
      cam.position.set(...eye);
      cam.lookAt(...look);
      cam.updateMatrixWorld();
      const focal = cam.projectionMatrix.elements[5] * 0.5 * H;
      const p = cam.projectionMatrix.clone();
      const m = maxSize / 2 + 1;
      p.elements[0] *= W / (W + 2 * m);
      p.elements[5] *= H / (H + 2 * m);
      const wide = new THREE.Frustum().setFromProjectionMatrix(new THREE.Matrix4().multiplyMatrices(p, cam.matrixWorldInverse));
      const box = new THREE.Box3();
      const view: ChunkView = { eye, focalPx: focal, near: cam.near, rMinPx, cullBack: true, chunkVisible: (a, b) => wide.intersectsBox(box.set(new THREE.Vector3(...a), new THREE.Vector3(...b))) };
      const tileThreshold = radiusThreshold(rMinPx, cam.near, focal);
      const cull = noCull();
      const ranges = chunkDrawRanges(t.chunks, t.radius, tileThreshold, view, cull);
      const drawn = new Uint8Array(t.count);
      for (let k = 0; k < ranges.length; k += 2) drawn.fill(1, ranges[k], ranges[k] + ranges[k + 1]);
      expect(cull.tilePrefix).toBe(prefixLength(t.radius, tileThreshold));
      expect(cull.drawn + cull.frustum + cull.backFacing + cull.small).toBe(cull.tilePrefix);
      expect(drawn.reduce((a, b) => a + b, 0)).toBe(cull.drawn);
      let inking = 0;
      for (let j = 0; j < t.count; ++j) {
        const q = new THREE.Vector3(t.position[3 * j], t.position[3 * j + 1], t.position[3 * j + 2]);
        const toEye = cam.position.clone().sub(q);
        const cosv = new THREE.Vector3(t.normal[3 * j], t.normal[3 * j + 1], t.normal[3 * j + 2]).dot(toEye) / toEye.length();
        const w = -q.clone().applyMatrix4(cam.matrixWorldInverse).z;
        const rPx = (t.radius[j] * focal) / w;
        const tone = (Math.PI * 0.25 * maxSize * maxSize) / (0.8660254 * rPx * rPx) / Math.max(cosv, 0.1);
        const ink = cosv >= 0 && w > 0 && wide.containsPoint(q) && tone / saturation < fade;
        if (ink) expect(drawn[j]).toBe(1);
        if (ink) inking++;
      }
      expect(cull.drawn).toBeLessThan(Math.max(3 * inking, 0.6 * t.count));
    }
  });

  it('merges adjacent drawn chunks into one range', () => {
    const t = chunkTile(sphereTile(3000), 100);
    const ranges = chunkDrawRanges(t.chunks, t.radius, 0, { eye: [0, 0, 100], focalPx: 1e6, near: 1, rMinPx: 0.1 }, noCull());
    expect(ranges).toEqual([0, 3000]);
  });
});
