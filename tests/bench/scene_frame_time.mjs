// Browser frame time of an animated scene vs the same scene frozen (issue 10, acceptance 8; target
// animated <= 1.3x static), at 100K points: the heartbeat of tests/browser/gltf_fixtures.mjs built
// by a real stipple-server, drawn by the scene viewer in Debian Chromium (SwiftShader WebGL2).
// "Animated": every frame moves the clip on by 1/60 s, so it poses the scene on the CPU, uploads
// the corners and runs the deformation pass before drawing; "static": the same drawing at a fixed
// time (no deformation pass). Both are the mean over FRAMES frames, best of ROUNDS alternating rounds.
// Usage: node tests/bench/scene_frame_time.mjs [POINTS] (environment as tests/browser/harness.mjs).
import { heartbeat } from '../browser/gltf_fixtures.mjs';
import { buildJob, newPage, requirePrerequisites, sceneReady, startStack } from '../browser/harness.mjs';

requirePrerequisites('scene frame-time benchmark');
const points = Number(process.argv[2] ?? 100000);
const FRAMES = 5;
const ROUNDS = 3;

const stack = await startStack();
try {
  const id = await buildJob(stack.base, heartbeat().bytes, 'heartbeat.glb', { points, seed: 1 });
  const page = await newPage(stack.browser);
  await page.goto(`${stack.base}/#/jobs/${id}?az=0&el=0&dist=3.5&style=transparent,stippled`);
  await sceneReady(page);
  const r = await page.evaluate(
    ([frames, rounds]) => {
      const s = window.stippler.scene;
      const animated = [], frozen = [];
      for (let i = 0; i < rounds; ++i) {
        animated.push(s.frameTime(frames, true));
        frozen.push(s.frameTime(frames, false));
      }
      const st = window.stippler.stats();
      return { animated: Math.min(...animated), static: Math.min(...frozen), points: st.total, width: st.width, height: st.height };
    },
    [FRAMES, ROUNDS],
  );
  const out = { ...r, ratio: +(r.animated / r.static).toFixed(3), animated: +r.animated.toFixed(1), static: +r.static.toFixed(1) };
  console.log(JSON.stringify(out));
  await page.close();
} finally {
  await stack.stop();
}
