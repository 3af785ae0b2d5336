// The real-parts harness of the browser tests (viewer.test.mjs, scene_viewer.test.mjs) and the
// browser benchmark: a stipple-server with real workers on 127.0.0.1, serving the built web client,
// and Debian Chromium (SwiftShader WebGL2) driven by playwright-core.
// Environment: STIPPLE_SERVER, STIPPLE_WORKER (optional), STIPPLE_WEB_DIST, STIPPLE_CHROMIUM.
import { spawn } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

export const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const serverBin = process.env.STIPPLE_SERVER ?? join(root, 'build/server/stipple-server');
const dist = process.env.STIPPLE_WEB_DIST ?? join(root, 'web_client/dist');
const chromiumPath = process.env.STIPPLE_CHROMIUM ?? '/usr/bin/chromium';
const workerBin = process.env.STIPPLE_WORKER ?? null;
const FLAGS = ['--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--no-sandbox',
  '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run'];

// Exits 77 (ctest: skipped) when a prerequisite is missing.
export function requirePrerequisites(what) {
  const missing = [
    [serverBin, 'stipple-server (build target stipple-server, or set STIPPLE_SERVER)'],
    [join(dist, 'index.html'), 'the built web client (build target stipple_web)'],
    [chromiumPath, 'chromium (scripts/install-deps.sh --browser)'],
    ...(workerBin ? [[workerBin, 'stipple-worker (build target stipple-worker)']] : []),
    [join(root, 'web_client/node_modules/playwright-core'), 'web_client/node_modules (npm ci)'],
  ].filter(([p]) => !existsSync(p));
  if (missing.length === 0) return;
  for (const [p, m] of missing) console.log(`${what} skipped: missing ${m}: ${p}`);
  process.exit(77);
}

export const webRequire = createRequire(join(root, 'web_client/package.json'));

export async function waitFor(fn, what, timeoutMs) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > deadline) throw new Error(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 50));
  }
}

// Starts the server (and `workers` workers) in a fresh folder `work` (named from `prefix`) and
// Chromium; stop() ends both and removes the folder.
export async function startStack({ workers = 1, prefix = 'stipple-scene-browser-' } = {}) {
  const work = mkdtempSync(join(tmpdir(), prefix));
  const portFile = join(work, 'port');
  const server = spawn(serverBin, ['--port', '0', '--port-file', portFile, '--host', '127.0.0.1', '--data', join(work, 'data'), '--workers', String(workers), '--web', dist, ...(workerBin ? ['--worker-bin', workerBin] : [])], { stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  server.stdout.on('data', (d) => (log += d));
  server.stderr.on('data', (d) => (log += d));
  server.on('exit', (code) => {
    if (code !== null && code !== 0) console.log(`stipple-server exited ${code}:\n${log}`);
  });
  const port = await waitFor(() => existsSync(portFile) && readFileSync(portFile, 'utf8').trim(), 'the port file', 15000);
  const base = `http://127.0.0.1:${port}`;
  await waitFor(async () => (await fetch(`${base}/healthz`).catch(() => null))?.ok, '/healthz', 15000);
  const { chromium } = webRequire('playwright-core');
  const browser = await chromium.launch({ executablePath: chromiumPath, args: FLAGS });
  const stop = async () => {
    await browser.close();
    if (server.exitCode === null) {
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
    rmSync(work, { recursive: true, force: true });
  };
  return { base, browser, work, stop };
}

export async function newPage(browser, viewport = { width: 900, height: 700 }) {
  const page = await browser.newPage({ viewport });
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => m.type() === 'error' && !/Failed to load resource/.test(m.text()) && errors.push(m.text()));
  page.errors = errors;
  return page;
}

// Waits for the scene viewer (window.stippler.scene) to be ready, or fails with its error.
export async function sceneReady(page) {
  await page.waitForFunction(() => window.stippler && (window.stippler.error || (window.stippler.ready && window.stippler.scene)), null, { timeout: 120000 });
  const err = await page.evaluate(() => window.stippler.error);
  if (err) throw new Error(`scene viewer error: ${err}`);
}

// Posts a job over the API and waits for it to succeed; returns its id.
export async function buildJob(base, bytes, fileName, options) {
  const form = new FormData();
  form.append('mesh', new Blob([bytes]), fileName);
  form.append('options', JSON.stringify(options));
  const res = await fetch(`${base}/v1/jobs`, { method: 'POST', body: form });
  if (res.status !== 202) throw new Error(`POST /v1/jobs: ${res.status} ${await res.text()}`);
  const { id } = await res.json();
  await waitFor(async () => {
    const j = await (await fetch(`${base}/v1/jobs/${id}`)).json();
    if (j.status === 'failed') throw new Error(`job failed: ${JSON.stringify(j.error)}`);
    return j.status === 'succeeded';
  }, `job ${id}`, 600000);
  return id;
}
