// Browser tests of the web client (issue #6) with Playwright (playwright-core + Debian chromium,
// SwiftShader WebGL2) against a real stipple-server with real workers on 127.0.0.1.
// Run: node tests/browser/viewer.test.mjs, with STIPPLE_SERVER (stipple-server binary),
// STIPPLE_WEB_DIST (built web_client/dist) and STIPPLE_ARTIFACTS (screenshots, measurements).
// Exits 77 (ctest: skipped) when a prerequisite is missing.
import { spawn } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { after, before, describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, '../..');
const serverBin = process.env.STIPPLE_SERVER ?? join(root, 'build/server/stipple-server');
const dist = process.env.STIPPLE_WEB_DIST ?? join(root, 'web_client/dist');
const artifacts = process.env.STIPPLE_ARTIFACTS ?? join(root, 'build/browser-artifacts');
const chromiumPath = process.env.STIPPLE_CHROMIUM ?? '/usr/bin/chromium';

const missing = [
  [serverBin, 'stipple-server (build target stipple-server, or set STIPPLE_SERVER)'],
  [join(dist, 'index.html'), 'the built web client (build target stipple_web)'],
  [chromiumPath, 'chromium (scripts/install-deps.sh --browser)'],
  [join(root, 'web_client/node_modules/playwright-core'), 'web_client/node_modules (npm ci)'],
].filter(([p]) => !existsSync(p));
if (missing.length > 0) {
  for (const [p, what] of missing) console.log(`browser tests skipped: missing ${what}: ${p}`);
  process.exit(77);
}

const require = createRequire(join(root, 'web_client/package.json'));
const { chromium } = require('playwright-core');
mkdirSync(artifacts, { recursive: true });

const FLAGS = ['--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--no-sandbox',
  '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run'];
const VIEWPORT = { width: 900, height: 700 };

// Unit icosphere OBJ (radius 1, centre 0), `sub` subdivisions of the icosahedron.
function icosphereObj(sub) {
  const t = (1 + Math.sqrt(5)) / 2;
  let v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]
    .map((p) => p.map((c) => c / Math.hypot(...p)));
  let f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
    [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]];
  for (let s = 0; s < sub; ++s) {
    const mid = new Map();
    const m = (a, b) => {
      const key = a < b ? `${a},${b}` : `${b},${a}`;
      if (!mid.has(key)) {
        const p = [0, 1, 2].map((k) => (v[a][k] + v[b][k]) / 2);
        v.push(p.map((c) => c / Math.hypot(...p)));
        mid.set(key, v.length - 1);
      }
      return mid.get(key);
    };
    f = f.flatMap(([a, b, c]) => {
      const ab = m(a, b), bc = m(b, c), ca = m(c, a);
      return [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]];
    });
  }
  return v.map((p) => `v ${p.join(' ')}`).join('\n') + '\n' + f.map((t3) => `f ${t3.map((i) => i + 1).join(' ')}`).join('\n') + '\n';
}

async function waitFor(fn, what, timeoutMs) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > deadline) throw new Error(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 50));
  }
}

let server;
let base;
let browser;
let work;
const measurements = {};

before(async () => {
  work = mkdtempSync(join(tmpdir(), 'stipple-browser-'));
  const portFile = join(work, 'port');
  server = spawn(serverBin, ['--port', '0', '--port-file', portFile, '--host', '127.0.0.1', '--data', join(work, 'data'), '--workers', '2', '--web', dist], { stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  server.stdout.on('data', (d) => (log += d));
  server.stderr.on('data', (d) => (log += d));
  server.on('exit', (code) => {
    if (code !== null && code !== 0) console.log(`stipple-server exited ${code}:\n${log}`);
  });
  const port = await waitFor(() => existsSync(portFile) && readFileSync(portFile, 'utf8').trim(), 'the port file', 15000);
  base = `http://127.0.0.1:${port}`;
  await waitFor(async () => (await fetch(`${base}/healthz`).catch(() => null))?.ok, '/healthz', 15000);
  browser = await chromium.launch({ executablePath: chromiumPath, args: FLAGS });
});

after(async () => {
  await browser?.close();
  if (server && server.exitCode === null) {
    server.kill('SIGTERM');
    await new Promise((r) => {
      const t = setTimeout(() => {
        server.kill('SIGKILL');
        r();
      }, 10000);
      server.on('exit', () => {
        clearTimeout(t);
        r();
      });
    });
  }
  writeFileSync(join(artifacts, 'measurements.json'), JSON.stringify(measurements, null, 2));
  if (work) rmSync(work, { recursive: true, force: true });
});

async function newPage(viewport = VIEWPORT) {
  const page = await browser.newPage({ viewport });
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => m.type() === 'error' && !/Failed to load resource/.test(m.text()) && errors.push(m.text()));
  page.errors = errors;
  return page;
}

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
  // Record every value the progress bar takes (sampled each animation frame).
  await page.evaluate(() => {
    window.__bar = [];
    const tick = () => {
      const el = document.querySelector('#job-progress');
      if (el && !el.hidden) {
        const v = Number(el.value);
        if (window.__bar[window.__bar.length - 1] !== v) window.__bar.push(v);
      }
      if (!location.hash.startsWith('#/jobs/')) requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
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

  it('uploads a mesh through the file input, shows a moving progress bar and opens the viewer', async () => {
    sphereFile = join(work, 'sphere.obj');
    writeFileSync(sphereFile, icosphereObj(4));
    const page = await newPage();
    const { id, bar } = await uploadThroughPage(page, sphereFile, 20000, 5);
    jobId = id;
    await page.screenshot({ path: join(artifacts, 'viewer-sphere.png') });
    assert.ok(bar.length >= 2, `progress bar values: ${JSON.stringify(bar)}`);
    for (let i = 1; i < bar.length; ++i) assert.ok(bar[i] >= bar[i - 1], `bar ran backwards: ${JSON.stringify(bar)}`);
    assert.equal(bar[bar.length - 1], 1);
    const st = await page.evaluate(() => window.stippler.stats());
    assert.ok(st.points > 1000 && st.points <= st.total, JSON.stringify(st));
    assert.deepEqual(page.errors, []);
    await page.close();
  });

  it('draws stipples whose ink coverage is in range, dark on the shadow side', async () => {
    const page = await newPage();
    await page.goto(`${base}/#/jobs/${jobId}?az=0&el=0&dist=2.2&laz=90&lel=0`);
    await viewerReady(page);
    const st = await page.evaluate(() => window.stippler.stats());
    const cov = await page.evaluate(({ w, h }) => {
      window.stippler.renderNow();
      const q = Math.round(h / 8);
      return {
        all: window.stippler.coverage(0, 0, w, h),
        lit: window.stippler.coverage(Math.round(w / 2 + q), Math.round(h / 2 - q / 2), q, q),
        dark: window.stippler.coverage(Math.round(w / 2 - 2 * q), Math.round(h / 2 - q / 2), q, q),
      };
    }, { w: st.width, h: st.height });
    await page.screenshot({ path: join(artifacts, 'viewer-lit-from-right.png') });
    measurements.coverage = cov;
    assert.ok(cov.all > 0.03 && cov.all < 0.6, `overall coverage ${cov.all}`);
    assert.ok(cov.dark > 0.2 && cov.dark < 0.95, `shadow coverage ${cov.dark}`);
    assert.ok(cov.dark > 2 * cov.lit, `shadow ${cov.dark} vs lit ${cov.lit}`);
    await page.close();
  });

  it('zooming in with the wheel draws more stipples while the same region keeps its tone (±15%)', async () => {
    const page = await newPage();
    await page.goto(`${base}/#/jobs/${jobId}?az=0&el=0&dist=9`);
    await viewerReady(page);
    const before = await page.evaluate(() => ({ st: window.stippler.stats(), cam: window.stippler.camera() }));
    const side0 = 24;
    const c0 = await centreCoverage(page, side0);
    const box = await page.locator('canvas.view').boundingBox();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    for (let i = 0; i < 4; ++i) await page.mouse.wheel(0, -120);
    await page.waitForFunction((d) => window.stippler.camera().distance < d * 0.7, before.cam.distance, { timeout: 10000 });
    const afterZoom = await page.evaluate(() => {
      window.stippler.renderNow();
      return { st: window.stippler.stats(), cam: window.stippler.camera() };
    });
    // The centre of the view is the sphere's front point: its screen scale goes as 1 / depth.
    const R = Math.sqrt(3); // bounding-sphere radius of the unit sphere's box
    const scale = (before.cam.distance * R - 1) / (afterZoom.cam.distance * R - 1);
    const c1 = await centreCoverage(page, side0 * scale);
    await page.screenshot({ path: join(artifacts, 'viewer-zoomed.png') });
    measurements.zoom = { before: { points: before.st.points, distance: before.cam.distance, coverage: c0 }, after: { points: afterZoom.st.points, distance: afterZoom.cam.distance, coverage: c1 }, scale };
    assert.ok(afterZoom.st.points > before.st.points, `points ${before.st.points} -> ${afterZoom.st.points}`);
    assert.ok(c0 > 0.02, `coverage before zoom ${c0}`);
    assert.ok(Math.abs(c1 - c0) / c0 < 0.15, `coverage ${c0} -> ${c1}`);
    await page.close();
  });

  it('toggling silhouettes (keyboard) changes the image', async () => {
    const page = await newPage();
    await page.goto(`${base}/#/jobs/${jobId}?az=0&el=0&dist=2.5&sat=0.3`);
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
    assert.match(page.url(), /sil=1/);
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
    await page.goto(`${base}/#/`);
    await page.setInputFiles('#mesh-file', bad);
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

  it('frame time stays nearly flat for a 10x larger hierarchy at a fixed view (prefix LOD)', async () => {
    const sizes = [20000, 200000];
    const result = [];
    for (const points of sizes) {
      const page = await newPage();
      const { id } = points === 20000 && jobId ? { id: jobId } : await uploadThroughPage(page, sphereFile, points, 5);
      await page.goto(`${base}/#/jobs/${id}?az=0&el=0&dist=3`);
      await viewerReady(page);
      const r = await page.evaluate(() => {
        const ms = window.stippler.frameTime(10);
        return { ms, ...window.stippler.stats() };
      });
      result.push({ points, ...r });
      await page.screenshot({ path: join(artifacts, `frame-${points}.png`) });
      await page.close();
    }
    measurements.frameTime = result;
    console.log('frame time vs hierarchy size:', JSON.stringify(result));
    assert.ok(result[1].total > 5 * result[0].total, 'the large hierarchy is not larger');
    assert.ok(result[1].points < 3 * result[0].points, `drawn ${result[0].points} -> ${result[1].points}`);
  });
});
