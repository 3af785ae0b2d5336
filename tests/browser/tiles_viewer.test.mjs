// Browser test of the tile streaming viewer (issue 13): a real stipple-server with a real worker
// builds a 150,000-point sphere and a 150,000-point square (tiles/ beside hierarchy.drc), Debian
// Chromium opens them.
// Run: node tests/browser/tiles_viewer.test.mjs (environment: see harness.mjs). Exits 77 when a
// prerequisite is missing.
import { after, before, describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { icosphere, objText } from './fixtures.mjs';
import { buildJob, newPage, requirePrerequisites, startStack } from './harness.mjs';

requirePrerequisites('tiles viewer test');

const POINTS = 150000;
let stack;
let id;
let index;
let drcBytes;
let planeId;
let planeIndex;

// The square [-1, 1]² in the plane z = 0 as an n × n grid of quads, facing +z.
function planeObj(n) {
  const lines = [];
  for (let j = 0; j <= n; ++j) for (let i = 0; i <= n; ++i) lines.push(`v ${(2 * i) / n - 1} ${(2 * j) / n - 1} 0`);
  const v = (i, j) => j * (n + 1) + i + 1;
  for (let j = 0; j < n; ++j)
    for (let i = 0; i < n; ++i) lines.push(`f ${v(i, j)} ${v(i + 1, j)} ${v(i + 1, j + 1)}`, `f ${v(i, j)} ${v(i + 1, j + 1)} ${v(i, j + 1)}`);
  return lines.join('\n') + '\n';
}

before(async () => {
  stack = await startStack();
  id = await buildJob(stack.base, objText(icosphere(4)), 'sphere.obj', { points: POINTS, seed: 3 });
  index = await (await fetch(`${stack.base}/v1/jobs/${id}/tiles/index.json`)).json();
  drcBytes = (await (await fetch(`${stack.base}/v1/jobs/${id}/hierarchy.drc`)).arrayBuffer()).byteLength;
  planeId = await buildJob(stack.base, planeObj(40), 'square.obj', { points: POINTS, seed: 3 });
  planeIndex = await (await fetch(`${stack.base}/v1/jobs/${planeId}/tiles/index.json`)).json();
});

after(async () => {
  await stack?.stop();
});

// Opens the job's viewer with `query` and records every request URL; waits for `ready` (the first
// view complete) or fails with the viewer's error.
async function open(query, job = id) {
  const page = await newPage(stack.browser);
  page.urls = [];
  page.on('request', (r) => page.urls.push(r.url()));
  await page.goto(`${stack.base}/#/jobs/${job}?${query}`);
  await page.waitForFunction(() => window.stippler && (window.stippler.ready || window.stippler.error), null, { timeout: 120000 });
  assert.equal(await page.evaluate(() => window.stippler.error), null);
  return page;
}

const tileStats = (page) => page.evaluate(() => window.stippler.tiles());

// Moves the camera and waits until every tile the new view wants is resident.
async function moveTo(page, camera) {
  await page.evaluate((c) => window.stippler.setCamera(c), camera);
  await page.waitForFunction(() => (window.stippler.renderNow(), window.stippler.tiles().idle), null, { timeout: 120000, polling: 100 });
  return tileStats(page);
}

// Whether a box meets the frustum of a column-major view-projection matrix: not every corner
// outside the same clip plane (the conservative test three.js's Frustum.intersectsBox makes).
function boxMeetsFrustum(m, lo, hi) {
  const corners = [];
  for (let k = 0; k < 8; ++k) {
    const p = [k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]];
    const c = [0, 1, 2, 3].map((r) => m[r] * p[0] + m[4 + r] * p[1] + m[8 + r] * p[2] + m[12 + r]);
    corners.push(c);
  }
  for (let axis = 0; axis < 3; ++axis)
    for (const sign of [1, -1]) if (corners.every((c) => sign * c[axis] > c[3])) return false;
  return true;
}

const tileById = (idx, tid) => idx.tiles.find((t) => t.id === tid);
const grown = (t) => [t.bbox_min.map((v) => v - t.radius[1]), t.bbox_max.map((v) => v + t.radius[1])];

describe('tile streaming viewer against a real stipple-server', () => {
  it('draws the root tile first, before the rest of the hierarchy is fetched, and never reads hierarchy.drc', async () => {
    assert.ok(index.tiles.length > 8, `only ${index.tiles.length} tiles`);
    const page = await open('az=0&el=0&dist=3');
    const st = await tileStats(page);
    console.log('first stipple:', JSON.stringify({ ms: st.firstStippleMs, bytes: st.bytesAtFirstStipple, tiles: st.totalBytes, drc: drcBytes }));
    assert.ok(st.firstStippleMs > 0, 'no stipple drawn');
    assert.equal(st.bytesAtFirstStipple, index.tiles[0].bytes, 'the first frame waited for more than the root tile');
    assert.ok(st.bytesAtFirstStipple < 0.1 * drcBytes);
    assert.ok(st.bytesFetched > st.bytesAtFirstStipple, 'no finer tile fetched after the root');
    assert.equal(page.urls.filter((u) => u.includes('hierarchy.drc')).length, 0);
    assert.ok(page.urls.some((u) => u.endsWith('/tiles/index.json')));
    assert.deepEqual(page.errors, []);
    await page.close();
  });

  it('keeps the resident points within a small budget while orbiting close to the surface', async () => {
    const budget = 20000;
    const page = await open(`az=0&el=0&dist=1.3&budget=${budget}`);
    let st = await tileStats(page);
    assert.equal(st.budget, budget);
    for (const azimuth of [60, 120, 180, 240, 300, 0]) {
      st = await moveTo(page, { azimuth, elevation: 20, distance: 1.3 });
      assert.ok(st.residentPoints <= budget, `resident ${st.residentPoints} > ${budget} at azimuth ${azimuth}`);
    }
    console.log('budget:', JSON.stringify({ peak: st.peakResidentPoints, evicted: st.evicted, aborted: st.aborted, fetched: st.tilesFetched }));
    assert.ok(st.peakResidentPoints <= budget, `peak ${st.peakResidentPoints}`);
    assert.ok(st.evicted > 0, 'the orbit never needed an eviction: the test does not test the budget');
    const drawn = await page.evaluate(() => window.stippler.renderNow().points);
    assert.ok(drawn > 0);
    assert.ok(new URL(page.url()).hash.includes(`budget=${budget}`), 'the budget left the URL');
    assert.deepEqual(page.errors, []);
    await page.close();
  });

  it('zooming in fetches finer tiles for the visible region only', async () => {
    // The square seen face-on from +z, then from 0.3 bounding radii: the centre ~4% of it in view.
    const page = await open('az=0&el=0&dist=3', planeId);
    const far = await tileStats(page);
    // Close, then away again within one task (no fetch can finish in between): the requests of
    // the close view are cancelled, and nothing of them becomes resident.
    const cancelled = await page.evaluate(() => {
      const s = window.stippler;
      s.setCamera({ distance: 0.3 });
      s.renderNow();
      const asked = s.tiles().inFlight;
      s.setCamera({ distance: 3 });
      s.renderNow();
      return { asked, ...s.tiles() };
    });
    assert.ok(cancelled.asked > 0, 'the close view requested nothing');
    assert.equal(cancelled.aborted - far.aborted, cancelled.asked, 'not every request of the close view was cancelled');
    const back = await moveTo(page, { distance: 3 });
    assert.deepEqual(back.fetched, far.fetched, 'a cancelled tile became resident');
    const near = await moveTo(page, { azimuth: 0, elevation: 0, distance: 0.3 });
    const added = near.fetched.filter((t) => !far.fetched.includes(t)).map((t) => tileById(planeIndex, t));
    const finest = Math.min(...planeIndex.tiles.map((t) => t.levels[0]));
    const finestAdded = added.filter((t) => t.levels[0] === finest);
    const finestAll = planeIndex.tiles.filter((t) => t.id !== 'root' && t.levels[0] === finest);
    console.log('zoom:', JSON.stringify({ far: far.fetched.length, added: added.length, finest: `${finestAdded.length}/${finestAll.length}`, ids: added.map((t) => t.id), wanted: near.wanted, bytes: near.bytesFetched, total: near.totalBytes }));
    assert.ok(finestAdded.length > 0, 'no finest-level tile after zooming in');
    assert.ok(finestAdded.length <= finestAll.length / 2, `${finestAdded.length} of ${finestAll.length} finest tiles fetched for ~4% of the square`);
    const visible = added.filter((t) => boxMeetsFrustum(near.viewProjection, ...grown(t)));
    const related = (a, b) => a.id.slice(a.id.indexOf('-k') + 2).startsWith(b.id.slice(b.id.indexOf('-k') + 2)) || b.id.slice(b.id.indexOf('-k') + 2).startsWith(a.id.slice(a.id.indexOf('-k') + 2));
    // A tile outside the view is only allowed as a coarser tile covering a visible one's region.
    for (const t of added.filter((x) => !visible.includes(x)))
      assert.ok(visible.some((v) => v.levels[0] < t.levels[0] && related(v, t)), `${t.id} fetched but outside the view`);
    assert.ok(near.bytesFetched < near.totalBytes);
    assert.deepEqual(page.errors, []);
    await page.close();
  });

  it('the fully loaded static view draws the same ink as the whole hierarchy.drc', async () => {
    const coverage = async (query) => {
      const page = await open(query);
      const c = await page.evaluate(() => {
        window.stippler.renderNow();
        const s = window.stippler.stats();
        const q = Math.round(s.height / 4);
        return { all: window.stippler.coverage(0, 0, s.width, s.height), centre: window.stippler.coverage(Math.round(s.width / 2 - q / 2), Math.round(s.height / 2 - q / 2), q, q), tiles: window.stippler.tiles() !== null };
      });
      await page.close();
      return c;
    };
    for (const dist of [3, 1.5]) {
      const streamed = await coverage(`az=30&el=20&dist=${dist}&refine=0`); // the file's points only
      const whole = await coverage(`az=30&el=20&dist=${dist}&tiles=0`);
      console.log(`ink at distance ${dist}:`, JSON.stringify({ streamed, whole }));
      assert.ok(streamed.tiles && !whole.tiles);
      assert.ok(whole.all > 0.01, `no ink: ${whole.all}`);
      // Within 5%: the tiles' positions are quantized to 1/8 of a radius, hierarchy.drc's to 16 bits
      // (measured: 2.1-2.5% less ink streamed over the whole view, 0.9-1.1% at the centre).
      for (const k of ['all', 'centre']) assert.ok(Math.abs(streamed[k] - whole[k]) <= 0.05 * whole[k], `${k}: streamed ${streamed[k]} vs whole ${whole[k]}`);
    }
  });
});
