// Browser tests of the web client (issue #6) with Playwright (playwright-core + Debian chromium,
// SwiftShader WebGL2) against a real stipple-server with real workers on 127.0.0.1.
// Run: node tests/browser/viewer.test.mjs, with STIPPLE_SERVER (stipple-server binary), STIPPLE_WORKER
// (optional, else the server looks next to itself),
// STIPPLE_WEB_DIST (built web_client/dist) and STIPPLE_ARTIFACTS (screenshots, measurements).
// Exits 77 (ctest: skipped) when a prerequisite is missing.
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { after, before, describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { cubeObj, encodeIcoHierarchy, encodeMesh, icosphere, objText } from './fixtures.mjs';
import { newPage as newStackPage, requirePrerequisites, root, startStack, waitFor, webRequire } from './harness.mjs';

const artifacts = process.env.STIPPLE_ARTIFACTS ?? join(root, 'build/browser-artifacts');
requirePrerequisites('browser tests');
const encoderSync = await webRequire('draco3d').createEncoderModule({});
mkdirSync(artifacts, { recursive: true });

const VIEWPORT = { width: 900, height: 700 };

let stack;
let base;
let browser;
let work;
const measurements = {};

before(async () => {
  stack = await startStack({ workers: 2, prefix: 'stipple-browser-' });
  ({ base, browser, work } = stack);
});

after(async () => {
  writeFileSync(join(artifacts, 'measurements.json'), JSON.stringify(measurements, null, 2));
  await stack?.stop();
});

const newPage = (viewport = VIEWPORT) => newStackPage(browser, viewport);

const viewerReady = (page) =>
  page.waitForFunction(() => window.stippler && (window.stippler.ready || window.stippler.error), null, { timeout: 60000 })
    .then(() => page.evaluate(() => window.stippler.error))
    .then((err) => assert.equal(err, null, `viewer error: ${err}`));

// Uploads through the page's file input and returns the job id once the viewer opened.
async function uploadThroughPage(page, file, points, seed = 1) {
  await page.goto(`${base}/#/`);
  await page.setInputFiles('#mesh-file', file);
  await page.fill('#points', String(points));
  await page.fill('#seed', String(seed));
  // Record every value the progress bar takes (`value` is a reflected attribute: observe it).
  await page.evaluate(() => {
    window.__bar = [];
    const el = document.querySelector('#job-progress');
    new MutationObserver(() => {
      const v = Number(el.value);
      if (window.__bar[window.__bar.length - 1] !== v) window.__bar.push(v);
    }).observe(el, { attributes: true, attributeFilter: ['value', 'hidden'] });
  });
  await page.getByRole('button', { name: 'Build stipples' }).click();
  await page.waitForURL(/#\/jobs\/[0-9a-f]+/, { timeout: 120000 });
  const bar = await page.evaluate(() => window.__bar);
  const id = /#\/jobs\/([0-9a-f]+)/.exec(page.url())[1];
  await viewerReady(page);
  return { id, bar };
}

// Ink coverage of a centred square of side `side` pixels in the canvas framebuffer.
const centreCoverage = (page, side) =>
  page.evaluate((s) => {
    const st = window.stippler.stats();
    window.stippler.renderNow();
    return window.stippler.coverage(Math.round(st.width / 2 - s / 2), Math.round(st.height / 2 - s / 2), Math.round(s), Math.round(s));
  }, side);

describe('web client against a real stipple-server', () => {
  let sphereFile;
  let jobId;

  before(() => {
    sphereFile = join(work, 'sphere.obj');
    writeFileSync(sphereFile, objText(icosphere(3)));
  });

  it('uploads a mesh through the file input, shows a moving progress bar and opens the viewer', async () => {
    const page = await newPage();
    const { id, bar } = await uploadThroughPage(page, sphereFile, 100000, 5);
    jobId = id;
    await page.screenshot({ path: join(artifacts, 'viewer-sphere.png') });
    measurements.progressBar = bar;
    // It moved: at least one value strictly between empty and full, then full.
    assert.ok(bar.some((v) => v > 0 && v < 1), `progress bar values: ${JSON.stringify(bar)}`);
    for (let i = 1; i < bar.length; ++i) assert.ok(bar[i] >= bar[i - 1], `bar ran backwards: ${JSON.stringify(bar)}`);
    assert.equal(bar[bar.length - 1], 1);
    const st = await page.evaluate(() => window.stippler.stats());
    assert.ok(st.points > 1000 && st.points <= st.total, JSON.stringify(st));
    assert.deepEqual(page.errors, []);
    await page.close();
  });

  it('draws stipples whose ink coverage is in range, dark on the shadow side', async () => {
    const page = await newPage();
    // Lit from 60° to the right of the view direction, seen from the front: the right side faces
    // the light, the centre gets half of it, the left side none.
    await page.goto(`${base}/#/jobs/${jobId}?az=0&el=0&dist=8&laz=60&lel=0`);
    await viewerReady(page);
    const cov = await page.evaluate(() => {
      window.stippler.renderNow();
      const st = window.stippler.stats();
      const c = window.stippler.camera();
      const ppu = st.height / 2 / Math.tan((35 * Math.PI) / 360) / (c.distance * Math.sqrt(3) - 1);
      const q = Math.round(0.3 * ppu);
      const y = Math.round(st.height / 2 - q / 2);
      return {
        all: window.stippler.coverage(0, 0, st.width, st.height),
        lit: window.stippler.coverage(Math.round(st.width / 2 + 0.45 * ppu), y, q, q),
        centre: window.stippler.coverage(Math.round(st.width / 2 - q / 2), y, q, q),
        dark: window.stippler.coverage(Math.round(st.width / 2 - 0.45 * ppu - q), y, q, q),
      };
    });
    await page.screenshot({ path: join(artifacts, 'viewer-lit-from-right.png') });
    measurements.coverage = cov;
    assert.ok(cov.all > 0.005 && cov.all < 0.3, `overall coverage ${cov.all}`);
    assert.ok(cov.dark > 0.2 && cov.dark < 0.9, `shadow coverage ${cov.dark}`);
    assert.ok(cov.dark > 1.15 * cov.centre && cov.centre > 1.15 * cov.lit, `shadow ${cov.dark}, centre ${cov.centre}, lit ${cov.lit}`);
    await page.close();
  });

  it('zooming in with the wheel draws more stipples while the same region keeps its tone (±15%)', async () => {
    const page = await newPage();
    await page.goto(`${base}/#/jobs/${jobId}?az=0&el=0&dist=8`);
    await viewerReady(page);
    // The view centre is the sphere's front point at depth distance·R − 1 (R: bounding-sphere
    // radius of the unit sphere's box): a surface region there scales on screen as 1 / depth.
    const region = () => page.evaluate(() => {
      window.stippler.renderNow();
      const st = window.stippler.stats();
      const c = window.stippler.camera();
      const ppu = st.height / 2 / Math.tan((35 * Math.PI) / 360) / (c.distance * Math.sqrt(3) - 1);
      const side = Math.round(0.5 * ppu);
      const coverage = window.stippler.coverage(Math.round(st.width / 2 - side / 2), Math.round(st.height / 2 - side / 2), side, side);
      return { distance: c.distance, points: st.points, total: st.total, side, coverage };
    });
    const before = await region();
    await page.screenshot({ path: join(artifacts, 'viewer-before-zoom.png') });
    const box = await page.locator('canvas.view').boundingBox();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    for (let i = 0; i < 12; ++i) await page.mouse.wheel(0, -120);
    await page.waitForFunction((d) => window.stippler.camera().distance < d * 0.65, before.distance, { timeout: 10000 });
    // Streamed tiles (issue 13): the finer tiles of the new view arrive after the zoom.
    await page.waitForFunction(() => (window.stippler.renderNow(), window.stippler.tiles?.()?.idle ?? true), null, { timeout: 60000, polling: 100 });
    const after = await region();
    await page.screenshot({ path: join(artifacts, 'viewer-zoomed.png') });
    measurements.wheelZoom = { before, after };
    console.log('wheel zoom:', JSON.stringify(measurements.wheelZoom));
    assert.ok(before.points < before.total, `nothing cut at the far view: ${JSON.stringify(before)}`);
    assert.ok(after.points > 1.5 * before.points, `points ${before.points} -> ${after.points}`);
    assert.ok(before.coverage > 0.05, `coverage before zoom ${before.coverage}`);
    const rel = Math.abs(after.coverage - before.coverage) / before.coverage;
    assert.ok(rel < 0.15, `coverage ${before.coverage} -> ${after.coverage} (${(rel * 100).toFixed(1)}%)`);
    await page.close();
  });

  it('frame time at a fixed view grows far slower than a 10x larger hierarchy (real jobs)', async () => {
    const ids = {};
    for (const points of [20000, 200000]) {
      const form = new FormData();
      form.append('mesh', new Blob([readFileSync(sphereFile)]), 'sphere.obj');
      form.append('options', JSON.stringify({ points, seed: 5 }));
      const res = await fetch(`${base}/v1/jobs`, { method: 'POST', body: form });
      assert.equal(res.status, 202);
      ids[points] = (await res.json()).id;
    }
    const rows = [];
    for (const points of [20000, 200000]) {
      await waitFor(async () => {
        const j = await (await fetch(`${base}/v1/jobs/${ids[points]}`)).json();
        assert.notEqual(j.status, 'failed', JSON.stringify(j.error));
        return j.status === 'succeeded';
      }, `the ${points}-point job`, 120000);
      const page = await newPage();
      await page.goto(`${base}/#/jobs/${ids[points]}?az=0&el=0&dist=5`);
      await viewerReady(page);
      rows.push(await page.evaluate(() => ({ ms: +Math.min(...[0, 1, 2].map(() => window.stippler.frameTime(2))).toFixed(1), ...window.stippler.stats() })));
      await page.screenshot({ path: join(artifacts, `frame-job-${points}.png`) });
      await page.close();
    }
    measurements.frameTimeJobs = rows;
    console.log('frame time vs hierarchy size (real jobs):', JSON.stringify(rows));
    assert.ok(rows[1].total > 8 * rows[0].total);
    assert.ok(rows[1].points < 4 * rows[0].points, `drawn ${rows[0].points} -> ${rows[1].points}`);
  });

  it('toggling silhouettes (keyboard) changes the image', async () => {
    const page = await newPage();
    await page.goto(`${base}/#/jobs/${jobId}?az=0&el=0&dist=4&sat=0.3`);
    await viewerReady(page);
    const shot = () => page.locator('canvas.view').screenshot();
    const cov = () => page.evaluate(() => {
      window.stippler.renderNow();
      const s = window.stippler.stats();
      return window.stippler.coverage(0, 0, s.width, s.height);
    });
    const off = await cov();
    const imgOff = await shot();
    await page.getByLabel('Silhouettes').focus();
    await page.keyboard.press('Space');
    await page.waitForFunction(() => window.stippler.settings().silhouettes === true);
    const on = await cov();
    const imgOn = await shot();
    writeFileSync(join(artifacts, 'silhouettes-off.png'), imgOff);
    writeFileSync(join(artifacts, 'silhouettes-on.png'), imgOn);
    measurements.silhouettes = { off, on };
    assert.ok(!imgOff.equals(imgOn), 'image unchanged');
    assert.ok(on > off * 1.02, `coverage ${off} -> ${on}`);
    await page.waitForURL(/sil=1/); // the shareable link follows the setting
    // Transparent layer style (paper 6.1): no depth pass, back points drawn: more ink.
    await page.getByLabel('Layer style').selectOption('transparent');
    await page.waitForFunction(() => window.stippler.settings().layer === 'transparent');
    const transparent = await cov();
    writeFileSync(join(artifacts, 'layer-transparent.png'), await shot());
    measurements.silhouettes.transparent = transparent;
    assert.ok(transparent > on * 1.1, `coverage opaque ${on} -> transparent ${transparent}`);
    // Export of the current view as PNG.
    const [download] = await Promise.all([page.waitForEvent('download'), page.getByRole('button', { name: 'Export PNG', exact: true }).click()]);
    const png = readFileSync(await download.path());
    assert.equal(png.subarray(1, 4).toString('latin1'), 'PNG');
    assert.match(download.suggestedFilename(), /^stipple-[0-9a-f]+\.png$/);
    await page.close();
  });

  it('exports the current view as a valid SVG of circles and as a PDF (server routes)', async () => {
    const page = await newPage();
    await page.goto(`${base}/#/jobs/${jobId}?az=40&el=20&dist=3`);
    await viewerReady(page);
    const asked = [];
    page.on('request', (r) => r.url().includes('/view.') && asked.push(new URL(r.url()).searchParams));
    const [download] = await Promise.all([page.waitForEvent('download', { timeout: 60000 }), page.getByRole('button', { name: 'Export SVG' }).click()]);
    assert.match(download.suggestedFilename(), /^stipple-[0-9a-f]+\.svg$/);
    const svg = readFileSync(await download.path(), 'utf8');
    writeFileSync(join(artifacts, 'export-view.svg'), svg);
    // Valid: the browser's own XML parser reads it as SVG; circles, in the canvas's aspect.
    const check = await page.evaluate((text) => {
      const doc = new DOMParser().parseFromString(text, 'image/svg+xml');
      const root = doc.documentElement;
      const vb = (root.getAttribute('viewBox') ?? '').split(' ').map(Number);
      const s = window.stippler.stats();
      return { error: doc.querySelector('parsererror')?.textContent ?? null, tag: root.tagName, circles: doc.querySelectorAll('circle').length, aspect: vb[2] / vb[3], canvasAspect: s.width / s.height };
    }, svg);
    measurements.exportSvg = { bytes: svg.length, circles: check.circles };
    assert.equal(check.error, null);
    assert.equal(check.tag, 'svg');
    assert.ok(check.circles > 1000, `${check.circles} circles`);
    assert.ok(Math.abs(check.aspect - check.canvasAspect) < 0.02, `aspect ${check.aspect} vs ${check.canvasAspect}`);
    // The view is the viewer's: the server was asked for this camera.
    assert.ok(Math.abs(Number(asked[0].get('azimuth')) - 40) < 0.5, asked[0].toString());
    assert.ok(Math.abs(Number(asked[0].get('elevation')) - 20) < 0.5, asked[0].toString());
    const [pdf] = await Promise.all([page.waitForEvent('download', { timeout: 60000 }), page.getByRole('button', { name: 'Export PDF' }).click()]);
    assert.equal(readFileSync(await pdf.path()).subarray(0, 5).toString('latin1'), '%PDF-');
    assert.deepEqual(page.errors, []);
    await page.close();
  });

  it('sharp edges draw the cube edges over the stipples', async () => {
    const form = new FormData();
    form.append('mesh', new Blob([cubeObj()]), 'cube.obj');
    form.append('options', JSON.stringify({ points: 20000, seed: 2 }));
    const res = await fetch(`${base}/v1/jobs`, { method: 'POST', body: form });
    assert.equal(res.status, 202);
    const { id } = await res.json();
    await waitFor(async () => {
      const j = await (await fetch(`${base}/v1/jobs/${id}`)).json();
      assert.notEqual(j.status, 'failed', JSON.stringify(j.error));
      return j.status === 'succeeded';
    }, 'the cube job', 120000);
    const page = await newPage();
    await page.goto(`${base}/#/jobs/${id}?az=35&el=25&dist=3.5`);
    await viewerReady(page);
    const cov = () => page.evaluate(() => {
      window.stippler.renderNow();
      const s = window.stippler.stats();
      return window.stippler.coverage(0, 0, s.width, s.height);
    });
    const off = await cov();
    await page.getByLabel('Sharp edges').check();
    await page.waitForFunction(() => window.stippler.settings().edges === true);
    const on = await cov();
    await page.screenshot({ path: join(artifacts, 'cube-edges.png') });
    measurements.edges = { off, on };
    assert.ok(on > off + 0.002, `coverage ${off} -> ${on}`);
    await page.close();
  });

  it('is usable by keyboard and at phone width', async () => {
    const page = await newPage({ width: 390, height: 800 });
    await page.goto(`${base}/#/jobs/${jobId}`);
    await viewerReady(page);
    const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
    assert.ok(overflow <= 0, `horizontal overflow ${overflow}px`);
    const d0 = await page.evaluate(() => window.stippler.camera().distance);
    await page.locator('canvas.view').focus();
    await page.keyboard.press('+');
    await page.keyboard.press('+');
    await page.waitForFunction((d) => window.stippler.camera().distance < d, d0);
    await page.screenshot({ path: join(artifacts, 'viewer-phone.png'), fullPage: true });
    await page.close();
  });

  it('lists the job with its status and deletes it', async () => {
    // A second job just for deletion, created over the API.
    const form = new FormData();
    form.append('mesh', new Blob([readFileSync(sphereFile)]), 'sphere.obj');
    form.append('options', JSON.stringify({ points: 500, seed: 99 }));
    const res = await fetch(`${base}/v1/jobs`, { method: 'POST', body: form });
    assert.equal(res.status, 202);
    const { id } = await res.json();
    const page = await newPage();
    await page.goto(`${base}/#/jobs`);
    const items = page.locator('li.job');
    await items.first().waitFor();
    const first = await items.first().locator('a.open').getAttribute('href');
    assert.equal(first, `#/jobs/${id}`, 'newest job first');
    await page.screenshot({ path: join(artifacts, 'jobs.png') });
    await page.getByRole('button', { name: `Delete job ${id}` }).click();
    await page.locator(`a[href="#/jobs/${id}"]`).waitFor({ state: 'detached' });
    await page.close();
  });

  it('shows the server problem detail when an upload fails', async () => {
    const bad = join(work, 'broken.obj');
    writeFileSync(bad, 'this is not a mesh at all\n');
    const page = await newPage();
    // Listen before navigating: Playwright turns on file-chooser interception asynchronously, and a
    // chooser opened before that is lost.
    const chooser = new Promise((resolve) => page.once('filechooser', resolve));
    await page.goto(`${base}/#/`);
    // Keyboard only: the drop zone opens the file chooser with Enter.
    await page.locator('label.drop').focus();
    await page.keyboard.press('Enter');
    await (await chooser).setFiles(bad);
    await page.fill('#points', '1000');
    await page.getByRole('button', { name: 'Build stipples' }).click();
    const alert = page.locator('.error[role=alert]');
    await alert.waitFor({ state: 'visible', timeout: 60000 });
    const text = await alert.textContent();
    await page.screenshot({ path: join(artifacts, 'upload-failed.png') });
    // The same bytes over the API: the page must show the server's own detail.
    const form = new FormData();
    form.append('mesh', new Blob([readFileSync(bad)]), 'broken.obj');
    form.append('options', JSON.stringify({ points: 1000, seed: 1 }));
    const res = await fetch(`${base}/v1/jobs`, { method: 'POST', body: form });
    let detail;
    if (res.ok) {
      const { id } = await res.json();
      const job = await waitFor(async () => {
        const j = await (await fetch(`${base}/v1/jobs/${id}`)).json();
        return j.status === 'failed' ? j : null;
      }, 'the bad job to fail', 60000);
      detail = job.error.detail || job.error.title;
    } else {
      detail = (await res.json()).detail;
    }
    assert.ok(detail && detail.length > 0);
    assert.ok(text.includes(detail), `page shows "${text}", server said "${detail}"`);
    await page.close();
  });

});

// The local viewer (#/local, no server) with a large, perfectly nested hierarchy: icosphere
// vertices, 4x points per level, spacing halving per level — the case the tone function is built for.
describe('viewer LOD and tone on large hierarchies (local files)', () => {
  const files = {};

  before(() => {
    const E = encoderSync;
    writeFileSync(join(work, 'mesh.drc'), encodeMesh(E, icosphere(4)));
    for (const sub of [6, 7, 8]) {
      const h = encodeIcoHierarchy(E, sub);
      files[sub] = join(work, `hierarchy-${sub}.drc`);
      writeFileSync(files[sub], h.bytes);
    }
  });

  async function openLocal(sub, query, viewport = VIEWPORT) {
    const page = await newPage(viewport);
    await page.goto(`${base}/#/local?${query}`);
    await page.setInputFiles('#drc-files', [files[sub], join(work, 'mesh.drc')]);
    await viewerReady(page);
    return page;
  }

  it('zooming in draws more stipples while the same surface region keeps its tone (within 15%)', async () => {
    const page = await openLocal(7, 'az=0&el=0&dist=8');
    const R = Math.sqrt(3); // bounding-sphere radius (half the box diagonal) of the unit sphere
    const rows = [];
    for (const dist of [8, 4, 2]) {
      await page.evaluate((d) => window.stippler.setCamera({ distance: d }), dist);
      const st = await page.evaluate(() => (window.stippler.renderNow(), window.stippler.stats()));
      // The view centre is the sphere's front point at depth dist·R − 1: a surface patch there
      // scales on screen as 1 / depth. Region: 0.3 sphere radii wide.
      const pxPerUnit = st.height / 2 / Math.tan((35 * Math.PI) / 360) / (dist * R - 1);
      const side = 0.3 * pxPerUnit;
      rows.push({ dist, points: st.points, total: st.total, side: Math.round(side), coverage: await centreCoverage(page, side) });
      await page.screenshot({ path: join(artifacts, `tone-zoom-${dist}.png`) });
    }
    measurements.toneUnderZoom = rows;
    console.log('tone under zoom:', JSON.stringify(rows));
    for (let i = 1; i < rows.length; ++i) {
      assert.ok(rows[i].points > rows[i - 1].points, `points ${rows[i - 1].points} -> ${rows[i].points}`);
      const rel = Math.abs(rows[i].coverage - rows[0].coverage) / rows[0].coverage;
      assert.ok(rel < 0.15, `coverage ${rows[0].coverage} -> ${rows[i].coverage} (${(rel * 100).toFixed(1)}%)`);
    }
    assert.ok(rows[0].coverage > 0.05 && rows[0].coverage < 0.8, `coverage ${rows[0].coverage}`);
    await page.close();
  });

  it('frame time stays nearly flat for 4x and 16x larger hierarchies at a fixed view (prefix LOD)', async () => {
    const rows = [];
    for (const sub of [6, 7, 8]) {
      const page = await openLocal(sub, 'az=0&el=0&dist=3');
      const r = await page.evaluate(() => {
        // Best of 3 short runs: the machine is shared, the minimum is the least disturbed.
        const best = () => Math.min(...[0, 1, 2].map(() => window.stippler.frameTime(2)));
        const lod = { ms: best(), ...window.stippler.stats() };
        window.stippler.setLod(false);
        const all = { ms: window.stippler.frameTime(1), ...window.stippler.stats() };
        window.stippler.setLod(true);
        return { lod, all };
      });
      rows.push({ total: r.lod.total, drawn: r.lod.points, ms: +r.lod.ms.toFixed(1), msWithoutLod: +r.all.ms.toFixed(1), width: r.lod.width, height: r.lod.height });
      await page.screenshot({ path: join(artifacts, `frame-${r.lod.total}.png`) });
      await page.close();
    }
    measurements.frameTime = rows;
    console.log('frame time vs hierarchy size:', JSON.stringify(rows));
    const [small, , large] = rows;
    assert.ok(large.total > 10 * small.total);
    assert.ok(large.drawn < 1.5 * small.drawn, `drawn ${small.drawn} -> ${large.drawn}`);
    assert.ok(large.ms < 2.5 * small.ms + 5, `frame ${small.ms} ms -> ${large.ms} ms`);
  });
});
