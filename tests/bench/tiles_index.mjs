// The viewer's CPU cost of a tile index before its first stipple (issue 13, acceptance 2): JSON
// parse, parseTileIndex, tileDependencies and one selectTiles of the whole view, in Node on the
// web client's own code (bundled with esbuild), median of 5 runs.
// Usage: node tests/bench/tiles_index.mjs DIR/tiles/index.json
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { root, webRequire } from '../browser/harness.mjs';

const esbuild = webRequire('esbuild');
const src = join(root, 'web_client/src/tiles');
const code = (await esbuild.build({ stdin: { contents: `export * from './tile_index'; export * from './selection';`, resolveDir: src, loader: 'ts' }, bundle: true, write: false, format: 'esm', platform: 'node' })).outputFiles[0].text;
const m = await import(`data:text/javascript;base64,${Buffer.from(code).toString('base64')}`);
const text = readFileSync(process.argv[2], 'utf8');
const median = (xs) => xs.sort((a, b) => a - b)[xs.length >> 1];
const t = { parse: [], index: [], deps: [], select: [] };
let tiles = 0;
let wanted = 0;
for (let run = 0; run < 5; ++run) {
  let t0 = performance.now();
  const body = JSON.parse(text);
  t.parse.push(performance.now() - t0);
  t0 = performance.now();
  const index = m.parseTileIndex(body);
  t.index.push(performance.now() - t0);
  t0 = performance.now();
  const deps = m.tileDependencies(index);
  t.deps.push(performance.now() - t0);
  const c = index.bboxMin.map((v, k) => (v + index.bboxMax[k]) / 2);
  const r = Math.hypot(...index.bboxMax.map((v, k) => v - index.bboxMin[k])) / 2;
  const view = { eye: [c[0] + 3.5 * r, c[1], c[2]], focalPx: 700 / (2 * Math.tan((22.5 * Math.PI) / 180)), near: r * 0.01, rMinPx: 1.26 };
  t0 = performance.now();
  wanted = m.selectTiles(index, deps, view, 2000000).length;
  t.select.push(performance.now() - t0);
  tiles = index.tiles.length;
}
console.log(JSON.stringify({ bytes: text.length, tiles, wantedAtWholeView: wanted, ms: Object.fromEntries(Object.entries(t).map(([k, v]) => [k, +median(v).toFixed(2)])) }));
