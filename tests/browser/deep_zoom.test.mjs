// Browser test of the tone under zoom (issue 13, acceptance 1 in the browser): a real
// stipple-server with a real worker builds a 20,000-point unit sphere; Debian Chromium streams its
// tiles and the server's refinement blocks (GET /v1/jobs/{id}/refine/...). The ink of the same
// surface patch (normals within 15 degrees of the view axis) at the centre of the view, read from
// the canvas at distances 6, 3, 2, 1.5, 1.25 and 1.1, stays within 15% of the ink at 6; without
// refinement (refine=0) it does not, so the test can fail.
// Run: node tests/browser/deep_zoom.test.mjs (environment: see harness.mjs). Exits 77 when a
// prerequisite is missing.
import { after, before, describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { icosphere, objText } from './fixtures.mjs';
import { buildJob, newPage, requirePrerequisites, startStack } from './harness.mjs';

requirePrerequisites('deep zoom test');

const DISTANCES = [6, 3, 2, 1.5, 1.25, 1.1];
const FOV = 35; // degrees, vertical: VIEW_FOV of the viewer
let stack;
let id;

before(async () => {
  stack = await startStack({ prefix: 'stipple-deep-zoom-' });
  id = await buildJob(stack.base, objText(icosphere(4)), 'sphere.obj', { points: 20000, seed: 1 });
});

after(async () => {
  await stack?.stop();
});

// Half the side, in pixels, of the square inscribed in the patch's disc on a canvas of height h:
// the patch's rim (15 degrees from the axis on the unit sphere) seen from distance d.
function patchHalfSide(d, h) {
  const s = Math.sin((15 * Math.PI) / 180);
  const c = Math.cos((15 * Math.PI) / 180);
  const r = ((h / 2) * (s / (d - c))) / Math.tan((FOV * Math.PI) / 360);
  return r / Math.SQRT2;
}

// The viewer's distances are in its own bounding radius (half the bbox diagonal: sqrt(3) for the
// unit sphere); `stipple render`'s and the issue's are in the sphere's radius. The eye depth of the
// origin (w row of the view-projection) over the viewer's distance gives the viewer's radius.
async function viewerRadius(page) {
  return page.evaluate(() => {
    const t = window.stippler.tiles();
    return t.viewProjection[15] / window.stippler.camera().distance;
  });
}

// A compact line of the refinement streamer's counters (RefineStats), logged whenever they change.
function refineLine(r) {
  if (!r) return 'refinement: none';
  return `wanted ${r.wanted.length} missing ${r.missing.length} inFlight ${r.inFlight} fetched ${r.fetched} failed ${r.failed} busy ${r.busyRetries} aborted ${r.aborted} perLevel ${JSON.stringify(r.perLevel)}`;
}

// Moves the camera to d unit radii, draws one frame (the streamers choose for the new view), then
// waits, without drawing, until the tiles and the refinement the view wants are resident. The wait
// must not draw: on SwiftShader a frame of 100,000 stipples takes seconds under load, and a frame
// per poll queued GPU work faster than it ran, blocking the page (the "stall at level 4").
async function inkAt(page, d, refine, radius) {
  await page.evaluate((dist) => {
    window.stippler.setCamera({ azimuth: 0, elevation: 0, distance: dist });
    window.stippler.renderNow();
  }, d / radius);
  let last = '';
  const t0 = Date.now();
  for (;;) {
    const s = await page.evaluate(() => {
      const t = window.stippler.tiles();
      return { idle: t.idle, refine: t.refine };
    });
    const line = refineLine(s.refine);
    if (line !== last) console.log(`  d ${d} +${((Date.now() - t0) / 1000).toFixed(1)} s: tiles ${s.idle ? 'idle' : 'busy'}, ${line}`);
    last = line;
    if (s.idle && (!refine || (s.refine !== null && s.refine.idle))) break;
    if (Date.now() - t0 > 240000) throw new Error(`distance ${d}: the view never settled (${line})`);
    await new Promise((r) => setTimeout(r, 250));
  }
  return page.evaluate((half) => {
    const st = window.stippler.renderNow();
    const s = window.stippler.stats();
    const a = Math.min(half, s.width / 2, s.height / 2);
    const t = window.stippler.tiles();
    return { ink: window.stippler.coverage(Math.round(s.width / 2 - a), Math.round(s.height / 2 - a), Math.round(2 * a), Math.round(2 * a)), points: st.points, resident: t.residentPoints + (t.refine?.residentPoints ?? 0), refine: t.refine };
  }, patchHalfSide(d, await page.evaluate(() => window.stippler.stats().height)));
}

// One page per mode, zoomed in through the distances (the blocks of a far view stay resident for
// the nearer ones, as when a user zooms). SIZE x SIZE pixels: the blocks a view needs, and the
// software GPU's frame time, grow with its pixels.
const SIZE = Number(process.env.STIPPLE_DEEP_ZOOM_SIZE ?? 160);
async function zoom(refine) {
  const page = await newPage(stack.browser, { width: SIZE, height: SIZE });
  await page.goto(`${stack.base}/#/jobs/${id}?az=0&el=0&dist=6${refine ? '' : '&refine=0'}`, { timeout: 120000 });
  await page.waitForFunction(() => window.stippler && (window.stippler.ready || window.stippler.error), null, { timeout: 120000 });
  assert.equal(await page.evaluate(() => window.stippler.error), null);
  const radius = await viewerRadius(page);
  assert.ok(radius > 0.99 && radius < 2, `viewer radius ${radius}`);
  const out = [];
  for (const d of DISTANCES) {
    const t0 = Date.now();
    out.push({ d, ...(await inkAt(page, d, refine, radius)), seconds: (Date.now() - t0) / 1000 });
    console.log(`${refine ? 'refine' : 'refine=0'} distance ${d}: ink ${out.at(-1).ink.toFixed(3)}, drawn ${out.at(-1).points}, ${out.at(-1).seconds.toFixed(1)} s`);
  }
  assert.deepEqual(page.errors, []);
  await page.close();
  return out;
}

describe('tone under zoom in the browser (refinement blocks)', () => {
  it('holds the ink of the centre patch within 15% of the ink at distance 6', async () => {
    const withRefine = await zoom(true);
    for (const r of withRefine)
      console.log(`distance ${r.d}: ink ${r.ink.toFixed(3)} (${(100 * (r.ink / withRefine[0].ink - 1)).toFixed(1)}%), ${r.seconds.toFixed(1)} s, drawn ${r.points}, resident ${r.resident}, refinement ${JSON.stringify({ blocks: r.refine.residentBlocks, points: r.refine.residentPoints, deepest: r.refine.deepestDrawn, bytes: r.refine.bytesFetched, busy: r.refine.busyRetries, failed: r.refine.failed })}`);
    const flat = await zoom(false);
    console.log(`without refinement: ${flat.map((r) => `${r.d}: ${r.ink.toFixed(3)}`).join(', ')}`);
    const ink6 = withRefine[0].ink;
    assert.ok(ink6 > 0.05, `no ink at distance 6: ${ink6}`);
    for (const r of withRefine) {
      assert.ok(Math.abs(r.ink - ink6) <= 0.15 * ink6, `distance ${r.d}: ink ${r.ink} vs ${ink6} at 6`);
      assert.ok(r.resident <= 2_000_000, `distance ${r.d}: ${r.resident} points resident`);
    }
    assert.ok(withRefine.at(-1).refine.deepestDrawn >= 2, 'distance 1.1 drew no second refinement level');
    // The test can fail: without the blocks the close views lose their tone.
    assert.ok(flat.at(-1).ink < 0.85 * flat[0].ink, `without refinement: ${flat.at(-1).ink} vs ${flat[0].ink}`);
  });
});
