// What a streamed view draws and what its picture needs (issue 13, acceptance 2: frame time at
// depth), in Node on the web client's own selection code (bundled with esbuild) and the real
// tiles of a build: the wanted tiles of a view (all taken as resident), the per-tile prefixes a
// frame drew before chunks.ts, the points the chunks leave out (outside the widened frustum,
// back-facing, too small at the chunk's depth) and, point by point as stipple.vert decides
// (desired tone taken at its maximum, the saturation cap, so "can ink" is an upper bound), how
// many drawn points can ink at all. Fails (exit 1) when a left-out point could have inked: the
// chunks must not change the picture.
// Usage: node tests/bench/tiles_cull.mjs DIR [X,Y,Z] [DISTANCES]
//   DIR/tiles/index.json of a build; orbit about X,Y,Z (default: a front hoof of the horse) at
//   azimuth −90°, elevation 10°, the distances in bounding radii (default 3.5,1,0.25,0.06);
//   a 900×700 canvas (CANVAS=WxH; the bench page's is 546×544), fov 35°, maximum stipple size
//   3 px, saturation 0.6, opaque layer; CHUNK_POINTS=N tries another chunk size.
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { root, webRequire } from '../browser/harness.mjs';

const esbuild = webRequire('esbuild');
const draco = webRequire('draco3d');
const src = join(root, 'web_client/src');
const entry = `export * from './tiles/tile_index'; export * from './tiles/selection'; export * from './tiles/chunks';
export * from './tiles/decode_tile'; export * from './lod'; export * as THREE from 'three';`;
const code = (await esbuild.build({ stdin: { contents: entry, resolveDir: src, loader: 'ts' }, bundle: true, write: false, format: 'esm', platform: 'node' })).outputFiles[0].text;
const m = await import(`data:text/javascript;base64,${Buffer.from(code).toString('base64')}`);
const { THREE } = m;

const dir = process.argv[2];
const target = (process.argv[3] ?? '-0.0035,0.0392,-0.0743').split(',').map(Number);
const distances = (process.argv[4] ?? '3.5,1,0.25,0.06').split(',').map(Number);
const [W, H] = (process.env.CANVAS ?? "900x700").split("x").map(Number);
const [FOV, MAX_SIZE, SATURATION] = [35, 3, 0.6];
const index = m.parseTileIndex(JSON.parse(readFileSync(join(dir, 'tiles/index.json'), 'utf8')));
const deps = m.tileDependencies(index);
const radius = new THREE.Vector3(...index.bboxMax).distanceTo(new THREE.Vector3(...index.bboxMin)) / 2;
const fade = m.fadeFromLevelCounts(index.levelCounts);
const rMinPx = m.minRadiusPx(MAX_SIZE, fade, SATURATION, false);
const M = await draco.createDecoderModule({});
const cache = new Map();
const tileData = (i) => {
  if (!cache.has(i)) cache.set(i, m.chunkTile(m.decodeTile(M, readFileSync(join(dir, "tiles", index.tiles[i].file)), index.tiles[i].file), Number(process.env.CHUNK_POINTS ?? m.CHUNK_POINTS)));
  return cache.get(i);
};

function camera(distance) {
  const cam = new THREE.PerspectiveCamera(FOV, W / H, 0.01, 100);
  const t = new THREE.Vector3(...target);
  const [az, el, d] = [(-90 * Math.PI) / 180, (10 * Math.PI) / 180, distance * radius];
  cam.position.set(t.x + d * Math.cos(el) * Math.sin(az), t.y + d * Math.sin(el), t.z + d * Math.cos(el) * Math.cos(az));
  cam.lookAt(t);
  cam.near = Math.max(radius * 1e-3, (d - radius) * 0.5);
  cam.far = d + radius * 2;
  cam.updateProjectionMatrix();
  cam.updateMatrixWorld();
  return cam;
}

const frustumOf = (cam, marginPx) => {
  const p = cam.projectionMatrix.clone();
  p.elements[0] *= W / (W + 2 * marginPx);
  p.elements[5] *= H / (H + 2 * marginPx);
  return new THREE.Frustum().setFromProjectionMatrix(new THREE.Matrix4().multiplyMatrices(p, cam.matrixWorldInverse));
};

// stipple.vert for one point (desired tone at its cap): can it put ink on the 900×700 picture?
function canInk(t, j, cam, wide, focal) {
  const p = new THREE.Vector3(t.position[3 * j], t.position[3 * j + 1], t.position[3 * j + 2]);
  const n = new THREE.Vector3(t.normal[3 * j], t.normal[3 * j + 1], t.normal[3 * j + 2]);
  const toEye = cam.position.clone().sub(p);
  const cosv = n.dot(toEye) / Math.max(toEye.length(), 1e-20);
  if (cosv < 0) return false;
  const w = -p.clone().applyMatrix4(cam.matrixWorldInverse).z;
  if (w <= 0 || !wide.containsPoint(p)) return false;
  const rPx = (t.radius[j] * focal) / w;
  const tone = (Math.PI * 0.25 * MAX_SIZE * MAX_SIZE) / Math.max(0.8660254 * rPx * rPx, 1e-20) / Math.max(Math.abs(cosv), 0.1);
  return tone / SATURATION < fade;
}

const box = new THREE.Box3();
const out = { dir, tiles: index.tiles.length, points: index.pointCount, rMinPx: +rMinPx.toFixed(3), fade: +fade.toFixed(3), views: [] };
let violations = 0;
for (const distance of distances) {
  const cam = camera(distance);
  const frustum = new THREE.Frustum().setFromProjectionMatrix(new THREE.Matrix4().multiplyMatrices(cam.projectionMatrix, cam.matrixWorldInverse));
  const wide = frustumOf(cam, MAX_SIZE / 2 + 1);
  const focal = cam.projectionMatrix.elements[5] * 0.5 * H;
  const eye = [cam.position.x, cam.position.y, cam.position.z];
  const vis = (f) => (a, b) => f.intersectsBox(box.set(new THREE.Vector3(...a), new THREE.Vector3(...b)));
  const view = { eye, focalPx: focal, near: cam.near, rMinPx, boxVisible: vis(frustum), chunkVisible: vis(wide), cullBack: true };
  const needs = m.selectTiles(index, deps, view, 2000000);
  const cull = m.noCull();
  let inkDrawn = 0;
  let chunks = 0;
  let calls = 0;
  for (const n of needs) {
    if (!Number.isFinite(n.threshold)) continue;
    const t = tileData(n.tile);
    const ranges = m.chunkDrawRanges(t.chunks, t.radius, n.threshold, view, cull);
    const drawn = new Uint8Array(t.count);
    for (let k = 0; k < ranges.length; k += 2) for (let j = ranges[k]; j < ranges[k] + ranges[k + 1]; ++j) drawn[j] = 1;
    calls += ranges.length / 2;
    chunks += t.chunks.start.length;
    for (let c = 0; c < t.chunks.start.length; ++c) {
      const s = t.chunks.start[c];
      const prefix = m.prefixLength(t.radius, n.threshold, s, t.chunks.count[c]);
      for (let j = s; j < s + prefix; ++j) {
        const ink = canInk(t, j, cam, wide, focal);
        if (ink && drawn[j]) inkDrawn++;
        if (ink && !drawn[j]) violations++;
      }
    }
  }
  const v = { distance, wanted: needs.length, chunks, drawCalls: calls, ...cull, canInkOfDrawn: inkDrawn };
  out.views.push(v);
  console.error(JSON.stringify(v));
}
out.violations = violations;
console.log(JSON.stringify(out, null, 1));
process.exit(violations === 0 ? 0 : 1);
