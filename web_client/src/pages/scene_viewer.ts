// The scene viewer (#/jobs/{id} of a scene job, proto/scene-format.md): every object from its own
// hierarchy, deformed on the GPU by deform.vert, a style per object, a clip list, play/pause,
// a time slider and the speed. Clip, time, playing, speed, styles, camera and drawing settings
// live in the URL (replaceState), so the address is a shareable link.
import * as THREE from 'three';
import type { ApiClient } from '../api';
import { decodeGltfPrimitiveInWorker, decodeHierarchyInWorker } from '../draco/client';
import { parseCamera, parseViewerSettings, serializeViewState, type CameraState, type ViewerSettings } from '../options';
import { decodeSceneGlbDraco, readSceneGlb, type SceneGlb } from '../scene/gltf';
import { evaluatePose } from '../scene/pose';
import { OBJECT_STYLES, SceneRenderer, type ObjectStyle, type SceneFrameStats } from '../scene/scene_renderer';
import { advance, parseSceneState, serializeSceneState, type SceneInfo, type SceneState } from '../scene/scene_state';
import { hexToRgb } from '../viewer/renderer';
import { field, h } from './dom';
import { cameraHook, closeView, HashSaver, observeResize, OrbitView, viewShell } from './view_page';

const BOX_SAMPLES = 33; // as the C++ clip_box: the camera frames the scene at every time

// Test and automation hook of the scene viewer (window.stippler.scene).
export interface SceneHook {
  info: SceneInfo;
  state: () => SceneState;
  setStyle: (object: number, style: ObjectStyle) => void;
  setTime: (seconds: number) => void;
  play: () => void;
  pause: () => void;
  // The GPU's deformed points at the current time, read back from transform feedback.
  deformed: () => { objects: { face: number[]; uv: number[]; position: number[]; radius: number[] }[] };
  // Fractions of a framebuffer rectangle (origin top-left) that are paper and ink-dark, and the
  // luminance (Rec. 709, 0..255) of each of its pixels, rows top to bottom.
  pixels: (x: number, y: number, w: number, h: number) => { paper: number; dark: number; lum: number[] };
  // World points (xyz triples) -> framebuffer pixels (x, y pairs, origin top-left) with the camera.
  project: (xyz: number[]) => number[];
  // Mean frame time (ms) over `frames` frames, with the clip playing (animated) or frozen.
  frameTime: (frames: number, animated: boolean) => number;
}

interface SceneJson extends SceneInfo {
  format?: string;
  version?: number;
}

function parseSceneJson(bytes: ArrayBuffer): SceneJson {
  const j = JSON.parse(new TextDecoder().decode(bytes)) as SceneJson;
  if (!j || j.format !== 'stipple-scene' || (j.version !== 1 && j.version !== 2)) throw new Error('scene.json: not a version-1 or -2 stipple-scene');
  if (!Array.isArray(j.objects) || j.objects.length === 0 || j.objects.length > 100000) throw new Error('scene.json: no objects');
  const clips = Array.isArray(j.clips) ? j.clips : [];
  return {
    objects: j.objects.map((o, k) => ({ name: typeof o?.name === 'string' ? o.name : `object${k}`, style: o?.style })), // style: checked by defaultStyle
    clips: clips.map((c, i) => ({ name: typeof c?.name === 'string' ? c.name : `clip${i}`, duration: Number.isFinite(c?.duration) && c.duration > 0 ? c.duration : 0 })),
  };
}

// The box of every vertex at BOX_SAMPLES times of every clip (the rest pose without clips).
function sceneBox(s: SceneGlb): THREE.Box3 {
  const box = new THREE.Box3();
  const v = new THREE.Vector3();
  const times: [number, number][] = s.clips.length === 0 ? [[-1, 0]] : s.clips.flatMap((c, i) => Array.from({ length: BOX_SAMPLES }, (_, k) => [i, (c.duration * k) / (BOX_SAMPLES - 1)] as [number, number]));
  for (const [clip, t] of times)
    for (const p of evaluatePose(s, clip, t).positions) for (let i = 0; i < p.length; i += 3) box.expandByPoint(v.set(p[i], p[i + 1], p[i + 2]));
  return box;
}

export function sceneViewerPage(root: HTMLElement, api: ApiClient, id: string, query: URLSearchParams): () => void {
  let settings: ViewerSettings = parseViewerSettings(query);
  const initialCamera = parseCamera(query);
  const { status, canvas, readout, panel, fail } = viewShell(root, {
    title: `Scene job ${id}`,
    loading: 'Loading the scene…',
    canvasLabel: 'Animated stipple scene: drag to orbit, right-drag or arrow keys to pan, wheel to zoom',
    panelLabel: 'Scene controls',
    cannotShow: 'Cannot show this scene.',
    progressBar: false,
  });

  let renderer: SceneRenderer | null = null;
  let info: SceneInfo = { objects: [], clips: [] };
  let state: SceneState = { clip: -1, time: 0, playing: false, speed: 1, styles: [] };
  const view = new OrbitView();
  const { camera, target } = view;
  let dirty = true;
  let raf = 0;
  let last = 0;
  let stats: SceneFrameStats = { points: 0, total: 0, deformMs: 0 };
  let cancelled = false;
  const syncers: (() => void)[] = [];
  const disposers: (() => void)[] = [];

  const cameraState = (): CameraState => view.state();
  const applyCamera = (c: CameraState) => {
    view.place(c);
    dirty = true;
  };
  const url = new HashSaver(() => {
    const q = new URLSearchParams(serializeViewState(settings, cameraState()));
    serializeSceneState({ ...state, time: state.playing ? 0 : state.time }, info, q);
    return `#/jobs/${id}?${q.toString()}`;
  });
  const saveUrl = () => url.save();
  const update = (patch: Partial<SceneState>) => {
    state = { ...state, ...patch };
    syncers.forEach((f) => f());
    dirty = true;
    saveUrl();
  };
  const draw = (): SceneFrameStats => {
    if (!renderer) return stats;
    view.fit(canvas);
    view.clip();
    renderer.setTime(state.clip, state.time);
    stats = renderer.render(camera, settings, state.styles);
    return stats;
  };
  const duration = () => (state.clip >= 0 ? info.clips[state.clip].duration : 0);
  const loop = () => {
    raf = requestAnimationFrame(loop);
    // Wall time, not the frame's timestamp (headless browsers may tick those at a fixed rate);
    // a step is capped at 0.25 s so a stalled tab does not jump.
    const t = performance.now();
    if (!renderer) return;
    if (state.playing) {
      state.time = advance(state.time, last > 0 ? Math.min(0.25, (t - last) / 1000) : 0, state.speed, duration());
      syncers.forEach((f) => f());
      dirty = true;
    }
    last = t;
    if (!dirty) return;
    dirty = false;
    draw();
    readout.textContent = `${stats.points.toLocaleString('en-US')} of ${stats.total.toLocaleString('en-US')} points · t = ${state.time.toFixed(2)} s`;
  };

  const hook: SceneHook = {
    get info() {
      return info;
    },
    state: () => ({ ...state, styles: [...state.styles] }),
    setStyle: (k, st) => update({ styles: state.styles.map((s, i) => (i === k ? st : s)) }),
    setTime: (t) => update({ time: Math.min(Math.max(t, 0), duration()), playing: false }),
    play: () => update({ playing: state.clip >= 0 }),
    pause: () => update({ playing: false }),
    deformed: () => {
      if (!renderer) return { objects: [] };
      draw();
      const g = renderer.readDeformed();
      const r = renderer;
      return {
        objects: info.objects.map((_, k) => {
          const b = r.pointBegin[k], e = r.pointBegin[k + 1];
          return { face: Array.from(faces[k]), uv: Array.from(uvs[k]), position: Array.from(g.position.subarray(3 * b, 3 * e)), radius: Array.from(g.radius.subarray(b, e)) };
        }),
      };
    },
    pixels: (x, y, w, hh) => {
      const gl = renderer!.gl;
      const px = new Uint8Array(w * hh * 4);
      gl.readPixels(x, canvas.height - y - hh, w, hh, gl.RGBA, gl.UNSIGNED_BYTE, px);
      const paper = hexToRgb(settings.paperColor).map((c) => c * 255);
      let p = 0, dark = 0;
      const lum: number[] = new Array<number>(w * hh);
      for (let i = 0; i < px.length; i += 4) {
        if (Math.abs(px[i] - paper[0]) <= 2 && Math.abs(px[i + 1] - paper[1]) <= 2 && Math.abs(px[i + 2] - paper[2]) <= 2) ++p;
        const l = 0.2126 * px[i] + 0.7152 * px[i + 1] + 0.0722 * px[i + 2];
        if (l < 110) ++dark;
        const row = hh - 1 - Math.floor(i / 4 / w); // readPixels rows run bottom to top
        lum[row * w + ((i / 4) % w)] = l;
      }
      return { paper: p / (w * hh), dark: dark / (w * hh), lum };
    },
    project: (xyz) => {
      camera.updateMatrixWorld();
      const v = new THREE.Vector3();
      const out: number[] = [];
      for (let i = 0; i + 2 < xyz.length; i += 3) {
        v.set(xyz[i], xyz[i + 1], xyz[i + 2]).project(camera);
        out.push(((v.x + 1) / 2) * canvas.width, ((1 - v.y) / 2) * canvas.height);
      }
      return out;
    },
    frameTime: (frames, animated) => {
      if (!renderer) return 0;
      const r = renderer;
      const t0 = state.time;
      draw();
      r.finish();
      const start = performance.now();
      for (let i = 0; i < frames; ++i) {
        if (animated) state.time = advance(state.time, 1 / 60, 1, duration());
        draw();
      }
      r.finish();
      const ms = (performance.now() - start) / frames;
      state.time = t0;
      return ms;
    },
  };
  const faces: Int32Array[] = [];
  const uvs: Float32Array[] = [];
  window.stippler = {
    ready: false,
    error: null,
    stats: () => ({ points: stats.points, ranges: info.objects.length, total: stats.total, fps: 0, width: canvas.width, height: canvas.height }),
    renderNow: () => {
      const s = draw();
      return { points: s.points, ranges: info.objects.length, total: s.total };
    },
    // Ink coverage as the single-mesh viewer measures it: (paper − pixel) / (paper − ink) in luminance.
    coverage: (x, y, w, hh) => {
      if (!renderer) return 0;
      const lum = (c: number[]) => 255 * (0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]);
      const lp = lum(hexToRgb(settings.paperColor));
      const span = lp - lum(hexToRgb(settings.stippleColor));
      const px = hook.pixels(x, y, w, hh).lum;
      return Math.abs(span) > 1 ? px.reduce((a, l) => a + Math.min(1, Math.max(0, (lp - l) / span)), 0) / px.length : 0;
    },
    ...cameraHook(cameraState, applyCamera, saveUrl),
    settings: () => ({ ...settings }),
    set: (patch) => {
      settings = { ...settings, ...patch };
      dirty = true;
      saveUrl();
    },
    frameTime: (frames) => hook.frameTime(frames, state.playing),
    setLod: () => undefined,
    scene: hook,
  };

  const buildPanel = () => {
    const clipSel = h('select', { name: 'clip' }, ...(info.clips.length === 0 ? [h('option', { value: '-1', text: 'No clips (rest pose)' })] : info.clips.map((c, i) => h('option', { value: String(i), text: `${c.name} (${c.duration.toFixed(2)} s)` }))));
    clipSel.value = String(state.clip);
    clipSel.addEventListener('change', () => update({ clip: Number(clipSel.value), time: 0 }));
    const playBtn = h('button', { type: 'button', name: 'play', text: 'Play' });
    playBtn.addEventListener('click', () => update({ playing: !state.playing && state.clip >= 0 }));
    const slider = h('input', { type: 'range', name: 'time', min: 0, max: 1, step: 0.001, value: '0', 'aria-label': 'Time' });
    const timeOut = h('output', { text: '' });
    slider.addEventListener('input', () => update({ time: Number(slider.value) * duration(), playing: false }));
    const speedSel = h('select', { name: 'speed' }, ...[0.25, 0.5, 1, 2].map((v) => h('option', { value: String(v), text: `${v}×` })));
    speedSel.addEventListener('change', () => update({ speed: Number(speedSel.value) }));
    syncers.push(() => {
      clipSel.value = String(state.clip);
      playBtn.textContent = state.playing ? 'Pause' : 'Play';
      playBtn.setAttribute('aria-pressed', String(state.playing));
      playBtn.disabled = state.clip < 0;
      slider.disabled = state.clip < 0;
      slider.value = String(duration() > 0 ? state.time / duration() : 0);
      timeOut.textContent = `${state.time.toFixed(2)} s`;
      if ([...speedSel.options].some((o) => Number(o.value) === state.speed)) speedSel.value = String(state.speed);
    });
    const objectFields = info.objects.map((o, k) => {
      const sel = h('select', { name: `style-${k}`, 'aria-label': `Style of ${o.name}` }, ...OBJECT_STYLES.map((st) => h('option', { value: st, text: st })));
      sel.addEventListener('change', () => hook.setStyle(k, sel.value as ObjectStyle));
      syncers.push(() => (sel.value = state.styles[k]));
      return field(o.name, sel);
    });
    const range = (key: 'maxSize' | 'darkness' | 'lightAzimuth', label: string, min: number, max: number, step: number) => {
      const input = h('input', { type: 'range', min, max, step, name: key, value: String(settings[key]) });
      input.addEventListener('input', () => window.stippler?.set({ [key]: Number(input.value) }));
      return field(label, input);
    };
    panel.append(
      h('fieldset', {}, h('legend', { text: 'Animation' }), field('Clip', clipSel), h('div', { class: 'actions' }, playBtn), field('Time', slider, timeOut), field('Speed', speedSel)),
      h('fieldset', {}, h('legend', { text: 'Objects' }), ...objectFields),
      h('fieldset', {}, h('legend', { text: 'Drawing' }), range('lightAzimuth', 'Light direction', -180, 180, 1), range('darkness', 'Darkness', 0.2, 5, 0.05), range('maxSize', 'Maximum stipple size', 0.5, 16, 0.25)),
    );
    syncers.forEach((f) => f());
  };

  void (async () => {
    try {
      const [sj, glb] = await Promise.all([api.fetchSceneFile(id, 'scene.json'), api.fetchSceneFile(id, 'scene.glb')]);
      info = parseSceneJson(sj);
      const glbBytes = new Uint8Array(glb);
      const scene = readSceneGlb(glbBytes, await decodeSceneGlbDraco(glbBytes, decodeGltfPrimitiveInWorker));
      if (scene.meshes.length !== info.objects.length) throw new Error(`scene.glb has ${scene.meshes.length} meshes for ${info.objects.length} objects`);
      const hier = await Promise.all(info.objects.map(async (_, k) => decodeHierarchyInWorker(await api.fetchSceneFile(id, `objects/${k}/hierarchy.drc`), `objects/${k}/hierarchy.drc`)));
      if (cancelled) return;
      hier.forEach((hh) => (faces.push(hh.face), uvs.push(hh.uv)));
      state = parseSceneState(query, info);
      renderer = new SceneRenderer(canvas, scene, hier);
      const box = sceneBox(scene);
      box.getCenter(target);
      view.radius = Math.max(box.max.distanceTo(box.min) / 2, 1e-6);
      view.attach(canvas, () => {
        dirty = true;
        saveUrl();
      });
      buildPanel();
      applyCamera(initialCamera);
      disposers.push(observeResize(canvas, () => (dirty = true)));
      status.textContent = `Scene job ${id}: ${info.objects.length} objects (${info.objects.map((o) => o.name).join(', ')}), ${renderer.pointCount.toLocaleString('en-US')} points, ${info.clips.length} clips.`;
      draw();
      raf = requestAnimationFrame(loop);
      if (window.stippler) window.stippler.ready = true;
    } catch (e) {
      fail(e instanceof Error ? e.message : String(e));
    }
  })();

  return () => {
    cancelled = true;
    closeView(raf, [url, view, renderer], disposers);
  };
}
