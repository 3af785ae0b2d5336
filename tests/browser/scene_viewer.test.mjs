// Browser tests of the scene viewer (issue #10, acceptance 2's browser half, 5 and 7) with
// Playwright (playwright-core + Debian chromium, SwiftShader WebGL2) against a real stipple-server
// with real workers on 127.0.0.1. The heartbeat glTF is written by the test (gltf_fixtures.mjs)
// and checked with the Khronos validator first.
// Run: node tests/browser/scene_viewer.test.mjs (environment as harness.mjs; STIPPLE_ARTIFACTS for
// screenshots and measurements). Exits 77 (ctest: skipped) when a prerequisite is missing.
import { mkdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { after, before, describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { HEART, heartbeat, linearWeight } from './gltf_fixtures.mjs';
import { buildJob, newPage, requirePrerequisites, root, sceneReady, startStack, waitFor, webRequire } from './harness.mjs';

requirePrerequisites('scene browser tests');
const artifacts = process.env.STIPPLE_ARTIFACTS ?? join(root, 'build/browser-artifacts');
mkdirSync(artifacts, { recursive: true });
const measurements = {};
const SHELL = 0;
const HEART_OBJ = 1;

let stack;
let glbFile;
const scene = heartbeat();

before(async () => {
  stack = await startStack();
  glbFile = join(stack.work, 'heartbeat.glb');
  writeFileSync(glbFile, scene.bytes);
});

after(async () => {
  await stack?.stop();
  writeFileSync(join(artifacts, 'scene-measurements.json'), JSON.stringify(measurements, null, 2));
});

// The CPU reference (float64) of a point on face f of object k at time t, from the input meshes
// the test wrote and scene.json's face -> input triangle map: the morph pushes every vertex out
// by push * p * weight(t).
function referencePoint(k, f, u, v, t, faceMap) {
  const { mesh, push, keys } = k === SHELL ? { mesh: scene.meshes.shell, push: HEART.shellPush, keys: HEART.shellKeys } : { mesh: scene.meshes.heart, push: HEART.heartPush, keys: HEART.heartKeys };
  const w = linearWeight(keys, t);
  const tri = faceMap[k][f];
  const corner = (c) => {
    const i = mesh.index[3 * tri + c];
    return [0, 1, 2].map((e) => mesh.position[3 * i + e] + w * Math.fround(push * mesh.position[3 * i + e]));
  };
  const [a, b, c] = [corner(0), corner(1), corner(2)];
  return [0, 1, 2].map((e) => (1 - u - v) * a[e] + u * b[e] + v * c[e]);
}

// The canvas's own pixels as PNG (a screenshot would include the readout drawn over it).
async function canvasPng(page) {
  const url = await page.evaluate(() => (window.stippler.renderNow(), document.querySelector('canvas.view').toDataURL('image/png')));
  return Buffer.from(url.slice(url.indexOf(',') + 1), 'base64');
}

// Mean ink coverage of a region against its background luminance (a number or per-pixel array).
function coverage(lum, background, inkLum) {
  let sum = 0;
  lum.forEach((l, i) => {
    const bg = typeof background === 'number' ? background : background[i];
    sum += bg - inkLum > 1 ? Math.min(1, Math.max(0, (bg - l) / (bg - inkLum))) : 0;
  });
  return sum / lum.length;
}

function bboxDiagonal(t) {
  // Both objects are centred spheres: the shell (the larger) spans ±(1 + push * w) per axis at most.
  let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (const [mesh, push, keys] of [[scene.meshes.shell, HEART.shellPush, HEART.shellKeys], [scene.meshes.heart, HEART.heartPush, HEART.heartKeys]]) {
    const w = linearWeight(keys, t);
    for (let i = 0; i < mesh.position.length; i += 3)
      for (let e = 0; e < 3; ++e) {
        const p = mesh.position[i + e] + w * Math.fround(push * mesh.position[i + e]);
        lo[e] = Math.min(lo[e], p);
        hi[e] = Math.max(hi[e], p);
      }
  }
  return Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
}

describe('scene viewer against a real stipple-server', () => {
  let page;
  let jobId;

  it('the heartbeat test asset passes the Khronos glTF validator', async () => {
    const validator = webRequire('gltf-validator');
    const report = await validator.validateBytes(scene.bytes, { uri: 'heartbeat.glb', externalResourceFunction: () => Promise.reject(new Error('no external resources')) });
    assert.equal(report.issues.numErrors, 0, JSON.stringify(report.issues.messages.slice(0, 5)));
  });

  it('uploads the heartbeat through the page and lists its objects and clip', async () => {
    page = await newPage(stack.browser);
    await page.goto(`${stack.base}/#/`);
    await page.setInputFiles('#mesh-file', glbFile);
    await page.fill('#points', '20000');
    await page.fill('#seed', '1');
    await page.getByRole('button', { name: 'Build stipples' }).click();
    await page.waitForURL(/#\/jobs\/[0-9a-f]+/, { timeout: 120000 });
    jobId = /#\/jobs\/([0-9a-f]+)/.exec(page.url())[1];
    await sceneReady(page);
    const info = await page.evaluate(() => window.stippler.scene.info);
    assert.deepEqual(info.objects.map((o) => o.name), ['shell', 'heart']);
    assert.deepEqual(info.clips.map((c) => c.name), ['beat']);
    assert.equal(await page.getByLabel('Clip').inputValue(), '0');
    assert.deepEqual(page.errors, []);
  });

  it('press play: the stipples move between two screenshots 0.5 s apart', async () => {
    await page.getByLabel('Style of shell', { exact: true }).selectOption('transparent');
    await page.getByRole('button', { name: 'Play' }).click();
    await page.waitForFunction(() => window.stippler.scene.state().playing);
    const shot = () => canvasPng(page);
    const t0 = await page.evaluate(() => window.stippler.scene.state().time);
    const a = await shot();
    const start = Date.now();
    // 0.5 s of wall time later (the measurement itself, not a synchronisation).
    await page.waitForFunction((t) => performance.now() - t >= 500, await page.evaluate(() => performance.now()));
    // Software rendering on a loaded machine may take longer than that per frame: wait for the
    // clip to have moved on (one animation frame after the 0.5 s).
    await page.waitForFunction((t) => window.stippler.scene.state().time !== t, t0, { timeout: 30000 });
    const b = await shot();
    const t1 = await page.evaluate(() => window.stippler.scene.state().time);
    writeFileSync(join(artifacts, 'scene-play-a.png'), a);
    writeFileSync(join(artifacts, 'scene-play-b.png'), b);
    measurements.play = { t0, t1, wallMs: Date.now() - start };
    assert.notEqual(t0, t1, 'the clip time did not advance');
    assert.ok(!a.equals(b), 'the picture did not change while playing');
    await page.getByRole('button', { name: 'Pause' }).click();
    await page.waitForFunction(() => !window.stippler.scene.state().playing);
    await page.waitForURL(/style=transparent/); // the shareable link keeps the styles
  });

  it('points read back from the GPU lie on their deformed faces within 1e-5 of the bbox diagonal', async () => {
    const sj = await (await fetch(`${stack.base}/v1/jobs/${jobId}/scene.json`)).json();
    const faceMap = sj.objects.map((o) => o.faces.triangle);
    const rows = [];
    let rest = null;
    for (let i = 0; i < 10; ++i) {
      const t = (i * 1.0) / 9;
      const got = await page.evaluate((tt) => {
        window.stippler.scene.setTime(tt);
        return window.stippler.scene.deformed();
      }, t);
      if (i === 0) rest = got;
      const diag = bboxDiagonal(t);
      let worst = 0;
      let worstStretch = 0;
      got.objects.forEach((o, k) => {
        const push = k === SHELL ? HEART.shellPush : HEART.heartPush;
        const stretch = 1 + push * linearWeight(k === SHELL ? HEART.shellKeys : HEART.heartKeys, t);
        for (let p = 0; p < o.face.length; ++p) {
          const r = referencePoint(k, o.face[p], o.uv[2 * p], o.uv[2 * p + 1], t, faceMap);
          worst = Math.max(worst, Math.hypot(o.position[3 * p] - r[0], o.position[3 * p + 1] - r[1], o.position[3 * p + 2] - r[2]));
          // A uniform pulse by s scales every face's area by s^2: radius stretch s.
          worstStretch = Math.max(worstStretch, Math.abs(o.radius[p] / rest.objects[k].radius[p] - stretch));
        }
      });
      rows.push({ t: +t.toFixed(3), worstOverDiagonal: worst / diag, worstStretchError: worstStretch });
    }
    measurements.gpuReadback = rows;
    console.log('GPU readback vs CPU reference:', JSON.stringify(rows));
    for (const r of rows) {
      assert.ok(r.worstOverDiagonal < 1e-5, JSON.stringify(r));
      assert.ok(r.worstStretchError < 1e-4, JSON.stringify(r));
    }
  });

  it('frame coherence at 30 fps: stipples ride the surface, the ink of a region changes smoothly', async () => {
    await page.goto(`${stack.base}/#/jobs/${jobId}?az=0&el=0&dist=3.5&style=transparent,stippled`);
    await sceneReady(page);
    const frames = await page.evaluate(() => {
      const s = window.stippler.scene;
      const out = [];
      for (let i = 0; i <= 30; ++i) {
        s.setTime(i / 30);
        const d = s.deformed();
        const st = window.stippler.stats();
        const side = Math.round(st.height / 5);
        out.push({
          xy: s.project(d.objects.flatMap((o) => o.position)),
          ink: window.stippler.coverage(Math.round(st.width / 2 - side / 2), Math.round(st.height / 2 - side / 2), side, side),
          height: st.height,
        });
      }
      return out;
    });
    let jump = 0;
    const steps = [];
    for (let i = 1; i < frames.length; ++i) {
      const [a, b] = [frames[i - 1].xy, frames[i].xy];
      for (let p = 0; p < a.length; p += 2) jump = Math.max(jump, Math.hypot(b[p] - a[p], b[p + 1] - a[p + 1]));
      steps.push(Math.abs(frames[i].ink - frames[i - 1].ink));
    }
    const sorted = [...steps].sort((x, y) => x - y);
    const median = sorted[Math.floor(sorted.length / 2)];
    const largest = sorted[sorted.length - 1];
    // The C++ bound is 2 px at a 256 px picture (scene_draw_test): scaled to this canvas's height.
    const jumpPer256 = (jump * 256) / frames[0].height;
    measurements.coherence = { largestJumpPx: jump, height: frames[0].height, jumpPer256, inkStepLargest: largest, inkStepMedian: median };
    console.log('coherence:', JSON.stringify(measurements.coherence));
    assert.ok(jumpPer256 <= 2, JSON.stringify(measurements.coherence));
    assert.ok(largest <= 3 * median, JSON.stringify(measurements.coherence));
    await page.close();
    page = await newPage(stack.browser);
  });

  it('layers: transparent shell shows the heart, stippled shell hides it, shaded heart is grey', async () => {
    await page.goto(`${stack.base}/#/jobs/${jobId}?az=0&el=0&dist=3.5&t=0.3`);
    await sceneReady(page);
    // Centre square of a tenth of the canvas height: inside the heart's outline at t = 0.3.
    const look = async (shell, heart, name) => {
      await page.evaluate(([s, hh]) => {
        window.stippler.scene.setStyle(0, s);
        window.stippler.scene.setStyle(1, hh);
      }, [shell, heart]);
      const r = await page.evaluate(() => {
        window.stippler.renderNow();
        const st = window.stippler.stats();
        const side = Math.round(st.height / 10);
        return window.stippler.scene.pixels(Math.round(st.width / 2 - side / 2), Math.round(st.height / 2 - side / 2), side, side);
      });
      const png = await canvasPng(page);
      writeFileSync(join(artifacts, `scene-${name}.png`), png);
      return { ...r, png };
    };
    const seeInside = await look('transparent', 'stippled', 'shell-transparent-heart-stippled');
    const emptyInside = await look('transparent', 'hidden', 'shell-transparent-heart-hidden');
    const closed = await look('stippled', 'stippled', 'shell-stippled-heart-stippled');
    const closedEmpty = await look('stippled', 'hidden', 'shell-stippled-heart-hidden');
    const grey = await look('transparent', 'shaded', 'shell-transparent-heart-shaded');
    const greyAlone = await look('hidden', 'shaded', 'shell-hidden-heart-shaded');
    // Ink coverage against what lies under the stipples: the paper, or the grey heart alone.
    const PAPER = 0.2126 * 0xfb + 0.7152 * 0xf8 + 0.0722 * 0xf0;
    const INK = 0x1a;
    const cov = {
      frontAndBackShell: coverage(emptyInside.lum, PAPER, INK),
      frontShellOnly: coverage(closedEmpty.lum, PAPER, INK),
      shellOverGreyHeart: coverage(grey.lum, greyAlone.lum, INK),
      shellAndHeartStipples: coverage(seeInside.lum, PAPER, INK),
    };
    const strip = ({ png, lum, ...r }) => (void png, void lum, r);
    measurements.layers = { coverage: cov, seeInside: strip(seeInside), emptyInside: strip(emptyInside), closed: strip(closed), closedEmpty: strip(closedEmpty), grey: strip(grey), greyAlone: strip(greyAlone) };
    console.log('layers (centre square):', JSON.stringify(measurements.layers));
    // Shell stippled hides the heart: the same picture whether the heart is drawn or not.
    assert.ok(closed.png.equals(closedEmpty.png), 'the heart shows through the stippled shell');
    // Heart shaded: grey polygons there, no paper left.
    assert.ok(greyAlone.paper < 0.02 && greyAlone.dark < 0.1, JSON.stringify(strip(greyAlone)));
    assert.ok(grey.paper < 0.02, JSON.stringify(strip(grey)));
    assert.ok(emptyInside.paper > 0.05, JSON.stringify(strip(emptyInside)));
    // Shell stipples behind the opaque heart are hidden: the shell's ink over the heart is its
    // front half's (as with a stippled shell), well below front and back together.
    assert.ok(cov.shellOverGreyHeart < 0.75 * cov.frontAndBackShell, JSON.stringify(cov));
    assert.ok(Math.abs(cov.shellOverGreyHeart - cov.frontShellOnly) < 0.3 * cov.frontShellOnly, JSON.stringify(cov));
    // Transparent shell + stippled heart: the heart's stipples show inside the shell's outline.
    assert.ok(cov.shellAndHeartStipples > 1.2 * cov.frontShellOnly, JSON.stringify(cov));
    assert.ok(!seeInside.png.equals(emptyInside.png));
    // And through the page: the shell's select turns the picture from the heart alone into the
    // heart seen through the transparent shell.
    await page.getByLabel('Style of shell', { exact: true }).selectOption('transparent');
    await waitFor(() => page.evaluate(() => window.stippler.scene.state().styles[0] === 'transparent'), 'the style change', 10000);
    await page.evaluate(() => window.stippler.renderNow());
    const viaPage = await canvasPng(page);
    assert.ok(!viaPage.equals(greyAlone.png), 'the shell style select changed nothing');
    assert.ok(viaPage.equals(grey.png), 'the select gives another picture than the same styles set directly');
    await page.waitForURL(/style=transparent%2Cshaded|style=transparent,shaded/);
    assert.deepEqual(page.errors, []);
    await page.close();
  });

  it("starts with the styles the job's options chose; the URL keeps only changes to them", async () => {
    const id = await buildJob(stack.base, scene.bytes, 'heartbeat.glb', { points: 3000, objects: { shell: { style: 'transparent' }, heart: { style: 'shaded' } } });
    const p = await newPage(stack.browser);
    await p.goto(`${stack.base}/#/jobs/${id}`);
    await sceneReady(p);
    assert.deepEqual(await p.evaluate(() => window.stippler.scene.state().styles), ['transparent', 'shaded']);
    assert.equal(await p.getByLabel('Style of shell', { exact: true }).inputValue(), 'transparent');
    assert.equal(await p.getByLabel('Style of heart', { exact: true }).inputValue(), 'shaded');
    await p.getByLabel('Style of heart', { exact: true }).selectOption('hidden');
    await p.waitForURL(/style=transparent%2Chidden|style=transparent,hidden/);
    await p.getByLabel('Style of heart', { exact: true }).selectOption('shaded');
    await waitFor(() => !/style=/.test(p.url()), 'the URL without style entries', 10000);
    assert.deepEqual(p.errors, []);
    await p.close();
  });
});
