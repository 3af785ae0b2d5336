// Tile streaming viewer benchmark (issue 13, acceptance 2 and 5): a real stipple-server builds a
// mesh's hierarchy (tiles/ beside hierarchy.drc), Debian Chromium (SwiftShader WebGL2) opens it
// over loopback, streamed and whole-file (`tiles=0`), and measures:
//   * time to the first stipple (ms since navigation start; index.json + root tile vs the whole
//     hierarchy.drc + mesh.drc),
//   * tile bytes fetched during a scripted zoom, against hierarchy.drc and all tiles,
//   * resident points (peak) against the budget,
//   * frame times: the hook's synchronous frameTime (mean of 3) at each settled zoom step and the mean rAF
//     interval over 10 frames while the zoom animates (tiles arriving meanwhile), against the whole-file static view.
// Usage: node tests/bench/tiles_stream.mjs [MESH] [POINTS] [BUDGET]
//   (default ../shared/meshes/horse.ply, 1,000,000 points, 2,000,000; environment as harness.mjs).
//        node tests/bench/tiles_stream.mjs --import MESH DIR [REF_DIR] [BUDGET] [X,Y,Z]
//   serves existing `stipple build` outputs of MESH (DIR, and REF_DIR for comparison, e.g. 10M
//   and 100K points) through `stipple-server --import` instead of building, streamed only, and
//   zooms from the whole view onto the point X,Y,Z (default: a front hoof of the horse); per
//   step also the ink and frame with per-tile prefixes only (setTileCulling(false)), and the first
//   stipple after a click in the job list. FIRST_ONLY=1 skips the zoom.
import { spawnSync } from 'node:child_process';
import { existsSync, readFileSync } from 'node:fs';
import { basename, join } from 'node:path';
import { buildJob, newPage, requirePrerequisites, root, startStack } from '../browser/harness.mjs';

requirePrerequisites('tile streaming benchmark');
const mesh = process.argv[2] ?? join(root, '../shared/meshes/horse.ply');
const points = Number(process.argv[3] ?? 1000000);
const budget = Number(process.argv[4] ?? 2000000);
if (process.argv[2] !== '--import' && !existsSync(mesh)) {
  console.log(`tile streaming benchmark skipped: no mesh ${mesh}`);
  process.exit(77);
}
const VIEW = { azimuth: 90, elevation: 10 };
const ZOOM = [3.5, 2.5, 1.8, 1.3, 1.0, 0.8, 0.6];
const FRAMES = 3;
const PREFIX_FRAMES = Number(process.env.PREFIX_FRAMES ?? 2); // frames of the per-tile-prefix comparison (--import)
const RAF_FRAMES = 10;
const progress = (what) => console.error(`${new Date().toISOString().slice(11, 19)} ${what}`);

// Opens the viewer, waits for ready; returns the page and the ms (since navigation) of `ready`.
async function open(stack, id, query) {
  const page = await newPage(stack.browser);
  await page.goto(`${stack.base}/#/jobs/${id}?${query}`);
  await page.waitForFunction(() => window.stippler && (window.stippler.error || (window.stippler.ready && (window.__readyMs ??= performance.now()))), null, { timeout: 600000, polling: 'raf' });
  const err = await page.evaluate(() => window.stippler.error);
  if (err) throw new Error(err);
  return { page, readyMs: await page.evaluate(() => window.__readyMs) };
}

const settle = (page) => page.waitForFunction(() => (window.stippler.renderNow(), window.stippler.tiles().idle), null, { timeout: 600000, polling: 200 });

// Mean rAF interval while the camera moves from distance a to b over `frames` frames.
const animatedZoom = (page, a, b, frames) => animatedZoomAt(page, a, b, frames, VIEW);

if (process.argv[2] === '--import') await importedBench(process.argv.slice(3));
const stack = await startStack();
try {
  const t0 = Date.now();
  const id = await buildJob(stack.base, readFileSync(mesh), basename(mesh), { points, seed: 1 });
  const buildS = (Date.now() - t0) / 1000;
  progress(`built ${points} points in ${buildS} s`);
  const drc = (await (await fetch(`${stack.base}/v1/jobs/${id}/hierarchy.drc`)).arrayBuffer()).byteLength;
  const meshDrc = (await (await fetch(`${stack.base}/v1/jobs/${id}/mesh.drc`)).arrayBuffer()).byteLength;
  const index = await (await fetch(`${stack.base}/v1/jobs/${id}/tiles/index.json`)).json();
  const query = (d) => `az=${VIEW.azimuth}&el=${VIEW.elevation}&dist=${d}&budget=${budget}`;

  // Whole file: first stipple = ready (hierarchy.drc and mesh.drc fetched and decoded).
  const whole = await open(stack, id, `${query(ZOOM[0])}&tiles=0`);
  const wholeFrame = await whole.page.evaluate((f) => window.stippler.frameTime(f), FRAMES);
  const wholeRaf = await animatedZoom(whole.page, ZOOM[0], ZOOM[0], RAF_FRAMES);
  // The same views drawn from the whole file (everything resident): the streaming overhead.
  const wholeAt = {};
  for (const d of ZOOM)
    wholeAt[d] = await whole.page.evaluate(([d, f, view]) => {
      window.stippler.setCamera({ ...view, distance: d });
      return { ms: +window.stippler.frameTime(f).toFixed(1), drawn: window.stippler.stats().points };
    }, [d, FRAMES, VIEW]);
  await whole.page.close();
  progress(`whole file: ready ${whole.readyMs.toFixed(0)} ms, frame ${wholeFrame.toFixed(1)} ms`);

  // Streamed: first stipple from the root tile, then the scripted zoom.
  const s = await open(stack, id, query(ZOOM[0]));
  const first = await s.page.evaluate(() => window.stippler.tiles());
  await settle(s.page);
  const staticFrame = await s.page.evaluate((f) => window.stippler.frameTime(f), FRAMES);
  const staticRaf = await animatedZoom(s.page, ZOOM[0], ZOOM[0], RAF_FRAMES);
  progress(`streamed: first stipple ${first.firstStippleMs.toFixed(0)} ms, frame ${staticFrame.toFixed(1)} ms`);
  const steps = [];
  for (let k = 1; k < ZOOM.length; ++k) {
    const raf = await animatedZoom(s.page, ZOOM[k - 1], ZOOM[k], RAF_FRAMES);
    await settle(s.page);
    const r = await s.page.evaluate((f) => ({ ms: window.stippler.frameTime(f), st: window.stippler.stats(), t: window.stippler.tiles() }), FRAMES);
    steps.push({ distance: ZOOM[k], rafMs: +raf.toFixed(1), frameMs: +r.ms.toFixed(1), wholeMs: wholeAt[ZOOM[k]].ms, drawn: r.st.points, wholeDrawn: wholeAt[ZOOM[k]].drawn, resident: r.t.residentPoints, bytesFetched: r.t.bytesFetched });
    progress(JSON.stringify(steps[steps.length - 1]));
  }
  const end = await s.page.evaluate(() => window.stippler.tiles());
  await s.page.close();
  console.log(JSON.stringify({
    mesh: basename(mesh), points: index.point_count, buildS, tiles: index.tiles.length, budget,
    bytes: { hierarchyDrc: drc, meshDrc, allTiles: end.totalBytes, root: index.tiles[0].bytes, fetchedDuringZoom: end.bytesFetched },
    firstStippleMs: { streamed: +first.firstStippleMs.toFixed(0), wholeFile: +whole.readyMs.toFixed(0), streamedBytes: first.bytesAtFirstStipple },
    peakResidentPoints: end.peakResidentPoints, evicted: end.evicted, aborted: end.aborted,
    frameMs: { wholeStatic: +wholeFrame.toFixed(1), wholeStaticDrawn: wholeAt[ZOOM[0]].drawn, streamedStatic: +staticFrame.toFixed(1), wholeStaticRaf: +wholeRaf.toFixed(1), streamedStaticRaf: +staticRaf.toFixed(1) },
    zoom: steps,
  }, null, 1));
} finally {
  await stack.stop();
}

// --import mode: existing builds through `stipple-server --import`, streamed, zoomed onto a point.
async function importedBench(args) {
  const [mesh, dir, refDir] = args;
  const budgetArg = Number(args[3] ?? 2000000);
  const target = (args[4] ?? '-0.0035,0.0392,-0.0743').split(',').map(Number);
  const server = process.env.STIPPLE_SERVER ?? join(root, 'build/server/stipple-server');
  const HOOF = [3.5, 2.0, 1.0, 0.5, 0.25, 0.12, 0.06];
  const view = { azimuth: -90, elevation: 10 };
  const stack = await startStack({ workers: 0, prefix: 'stipple-tiles-bench-' });
  try {
    const importDir = (d) => {
      const r = spawnSync(server, ['--data', join(stack.work, 'data'), '--import', mesh, d], { encoding: 'utf8' });
      if (r.status !== 0) throw new Error(`--import ${d}: ${r.stderr}`);
      return r.stdout.trim();
    };
    const out = { mesh: basename(mesh), budget: budgetArg, target, view, runs: [] };
    for (const d of [dir, refDir].filter(Boolean)) {
      const t0 = Date.now();
      const id = importDir(d);
      progress(`imported ${d} as ${id} in ${(Date.now() - t0) / 1000} s`);
      const ixRes = await get(`${stack.base}/v1/jobs/${id}/tiles/index.json`);
      const indexBytes = (await ixRes.clone().arrayBuffer()).byteLength;
      const index = await ixRes.json();
      const job = await (await get(`${stack.base}/v1/jobs/${id}`)).json();
      const drc = job.result?.files?.['hierarchy.drc']?.size ?? -1;
      const page = await newPage(stack.browser);
      await page.goto(`${stack.base}/#/jobs/${id}?az=${view.azimuth}&el=${view.elevation}&dist=${HOOF[0]}&budget=${budgetArg}`);
      await page.waitForFunction(() => window.stippler?.error || window.stippler?.tiles?.()?.firstStippleMs > 0, null, { timeout: 600000, polling: 'raf' });
      const first = await page.evaluate(() => {
        const t = window.stippler.tiles();
        const ix = performance.getEntriesByType('resource').find((e) => e.name.endsWith('/tiles/index.json'));
        const rt = performance.getEntriesByType('resource').find((e) => e.name.endsWith('/tiles/root.drc'));
        const open = performance.getEntriesByName('stipple:open')[0]?.startTime ?? 0;
        const marks = Object.fromEntries(performance.getEntriesByType('mark').filter((m) => m.name.startsWith('stipple:')).map((m) => [m.name.slice(8), +(m.startTime - open).toFixed(0)]));
        return { error: window.stippler.error, sinceNavigation: t.firstStippleMs, sinceOpen: +(t.firstStippleMs - open).toFixed(0), sinceIndexRequest: ix ? t.firstStippleMs - ix.startTime : -1, indexMs: ix ? ix.responseEnd - ix.startTime : -1, rootStartAfterIndexStart: ix && rt ? rt.startTime - ix.startTime : -1, rootMs: rt ? rt.responseEnd - rt.startTime : -1, bytes: t.bytesAtFirstStipple, marksSinceOpen: marks };
      });
      if (first.error) throw new Error(first.error);
      progress(`${index.point_count} points: first stipple ${JSON.stringify(first)}`);
      await settle(page);
      const staticMs = await page.evaluate((f) => window.stippler.frameTime(f), FRAMES);
      await page.evaluate((p) => window.stippler.setTarget(p), target);
      const steps = [];
      // FIRST_ONLY=1: the first-stipple figures only (no zoom).
      for (let k = 0; k < (process.env.FIRST_ONLY ? 0 : HOOF.length); ++k) {
        const raf = await animatedZoomAt(page, HOOF[Math.max(0, k - 1)], HOOF[k], RAF_FRAMES, view);
        await settle(page);
        const r = await page.evaluate((f) => ({ ms: window.stippler.frameTime(f), st: window.stippler.stats(), t: window.stippler.tiles(), cam: window.stippler.camera() }), FRAMES);
        // The same view with per-tile prefixes only (the rule before tiles/chunks.ts): ink and frame.
        const ink = await page.evaluate((f) => {
          const { width: w, height: h } = window.stippler.stats();
          const inkOf = (on) => (window.stippler.setTileCulling(on), window.stippler.renderNow(), window.stippler.coverage(0, 0, w, h));
          const off = inkOf(false);
          const tilePrefixMs = window.stippler.frameTime(f);
          const drawnOff = window.stippler.stats().points;
          const on = inkOf(true);
          return { on: +on.toFixed(5), off: +off.toFixed(5), tilePrefixMs: +tilePrefixMs.toFixed(1), drawnOff };
        }, PREFIX_FRAMES);
        steps.push({ distance: HOOF[k], camera: r.cam, canvas: [r.st.width, r.st.height], wanted: r.t.wanted.length, rafMs: +raf.toFixed(1), frameMs: +r.ms.toFixed(1), drawn: r.st.points, drawCalls: r.st.ranges, cull: r.t.cull, refineDrawn: r.t.refine?.drawnPoints ?? 0,
          tilePrefixFrameMs: ink.tilePrefixMs, drawnTilePrefix: ink.drawnOff, ink: ink.on, inkTilePrefix: ink.off,
          resident: r.t.residentPoints, peakResident: r.t.peakResidentPoints, bytesFetched: r.t.bytesFetched, evicted: r.t.evicted, aborted: r.t.aborted });
        progress(JSON.stringify(steps[steps.length - 1]));
      }
      const end = await page.evaluate(() => window.stippler.tiles());
      await page.close();
      const click = await firstStippleAfterClick(stack, id);
      progress(`${index.point_count} points: first stipple after a click ${JSON.stringify(click)}`);
      out.runs.push({ dir: d, points: index.point_count, tiles: index.tiles.length, indexJsonBytes: indexBytes, rootBytes: index.tiles[0].bytes, allTileBytes: end.totalBytes, hierarchyDrc: drc,
        firstStipple: first, firstStippleAfterClick: click, staticFrameMs: +staticMs.toFixed(1), peakResidentPoints: end.peakResidentPoints, bytesFetched: end.bytesFetched, zoom: steps });
    }
    console.log(JSON.stringify(out, null, 1));
  } finally {
    await stack.stop();
  }
  process.exit(0);
}

// Opening a job as a user does from the job list (the app loaded, its decoder and WebGL context
// warm, the thumbnails in): ms from the click on the job's link to the first stipple, and the
// viewer's start-up marks since the click.
async function firstStippleAfterClick(stack, id) {
  const page = await newPage(stack.browser);
  try {
    await page.goto(`${stack.base}/#/jobs`);
    const link = `a.open[href^="#/jobs/${id}"]`;
    await page.waitForFunction((sel) => document.querySelector(sel) && performance.getEntriesByName('stipple:decoder-warm').length && performance.getEntriesByName('stipple:gl-warm').length, link, { timeout: 600000, polling: 100 });
    await page.waitForFunction(() => [...document.images].every((i) => i.complete), null, { timeout: 600000, polling: 500 }).catch(() => {});
    await page.evaluate(() => document.addEventListener('click', () => (window.__clickMs = performance.now()), { capture: true, once: true }));
    await page.click(link);
    await page.waitForFunction(() => window.stippler?.error || window.stippler?.tiles?.()?.firstStippleMs > 0, null, { timeout: 600000, polling: 'raf' });
    return await page.evaluate(() => {
      const c = window.__clickMs;
      const marks = Object.fromEntries(performance.getEntriesByType('mark').filter((m) => m.name.startsWith('stipple:') && m.startTime >= c).map((m) => [m.name.slice(8), +(m.startTime - c).toFixed(0)]));
      return { error: window.stippler.error, sinceClick: +(window.stippler.tiles().firstStippleMs - c).toFixed(0), marksSinceClick: marks };
    });
  } finally {
    await page.close();
  }
}

// fetch, once more on a socket the server closed meanwhile (keep-alive reuse after an idle spell).
function get(url) {
  return fetch(url).catch(() => fetch(url, { headers: { Connection: 'close' } }));
}

// animatedZoom along any view direction (hoisted: used above).
function animatedZoomAt(page, a, b, frames, view) {
  return page.evaluate(
    ([a, b, frames, view]) =>
      new Promise((resolve) => {
        const t = [];
        const step = (now) => {
          t.push(now);
          if (t.length > frames) return resolve((t[t.length - 1] - t[1]) / (t.length - 2));
          window.stippler.setCamera({ ...view, distance: a * Math.pow(b / a, t.length / frames) });
          requestAnimationFrame(step);
        };
        requestAnimationFrame(step);
      }),
    [a, b, frames, view],
  );
}
