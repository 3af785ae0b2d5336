// The viewer page (#/jobs/{id}?view): orbit/pan/zoom with mouse, wheel, touch and keyboard; the
// stipple drawing with its controls; points-drawn / fps readout; export (PNG, SVG, PDF). The view state lives
// in the URL (replaceState) so the address is a shareable link to this exact picture.
import * as THREE from 'three';
import { ApiClient, ApiError, isSceneJob, isTerminal, jobErrorMessage, overallProgress, type Job } from '../api';
import { decodeHierarchyInWorker, decodeMeshInWorker, warmDecoder } from '../draco/client';
import type { DecodedMesh } from '../draco/decode';
import { parseCamera, parseViewerSettings, serializeViewState, type CameraState, type ViewerSettings } from '../options';
import { colourControls, parseColourSettings, serializeColourSettings } from '../viewer/colour';
import { exportMenu } from '../viewer/export_menu';
import { StippleRenderer, type FrameStats } from '../viewer/renderer';
import { adoptRenderer } from '../viewer/warm';
import { field, h } from './dom';
import { refineEnabled } from '../tiles/refine_stream_open';
import { hierarchySource, openTileStream, parseTileOptions, prefetchTiles, serializeTileOptions, tileSource, type PointSource } from '../tiles/source';
import type { TileStats } from '../tiles/streamer';
import type { SceneHook } from './scene_viewer';
import { cameraHook, closeView, HashSaver, observeResize, OrbitView, VIEW_FOV, viewShell } from './view_page';

// Test and automation hook (window.stippler): what a browser test needs to read back.
export interface ViewerHook {
  ready: boolean;
  error: string | null;
  stats: () => FrameStats & { fps: number; width: number; height: number };
  renderNow: () => FrameStats;
  coverage: (x: number, y: number, w: number, h: number) => number;
  camera: () => CameraState;
  setCamera: (c: Partial<CameraState>) => void;
  settings: () => ViewerSettings;
  set: (patch: Partial<ViewerSettings>) => void;
  frameTime: (frames: number) => number;
  setLod: (enabled: boolean) => void;
  scene?: SceneHook; // the scene viewer only (pages/scene_viewer.ts)
  tiles?: () => TileStats | null; // issue 13: the tile streamer's counters (null: hierarchy.drc)
  setTarget?: (p: [number, number, number]) => void; // orbit about p (same direction and distance)
  setTileCulling?: (enabled: boolean) => void; // false: per-tile prefixes, no chunk culling (measurements)
}

declare global {
  interface Window {
    stippler?: ViewerHook;
  }
}

// The largest distance from c of the points and mesh vertices (flat xyz arrays).
function farthestFrom(c: THREE.Vector3, ...arrays: (ArrayLike<number> | null)[]): number {
  let r2 = 0;
  for (const a of arrays)
    for (let i = 0; a && i + 2 < a.length; i += 3) r2 = Math.max(r2, (a[i] - c.x) ** 2 + (a[i + 1] - c.y) ** 2 + (a[i + 2] - c.z) ** 2);
  return r2 > 0 ? Math.sqrt(r2) : 1;
}

// Files to show without a server: the output folder of `stipple build` (hierarchy.drc, and
// mesh.drc for the depth pass and edges).
export interface LocalFiles {
  name: string;
  hierarchy: ArrayBuffer;
  mesh: ArrayBuffer | null;
}

// onScene: called instead of loading hierarchy.drc when the job is a scene (scene_viewer.ts).
export function viewerPage(root: HTMLElement, api: ApiClient | null, id: string, query: URLSearchParams, local?: LocalFiles, onScene?: (job: Job) => void): () => void {
  let settings = parseViewerSettings(query);
  let colourSettings = parseColourSettings(query); // issue 11: viewer/colour.ts
  const initialCamera = parseCamera(query);
  const tileOptions = parseTileOptions(query); // issue 13: tiles/source.ts
  const disposers: (() => void)[] = [];
  performance.mark('stipple:open');
  warmDecoder();
  // Issue 13: the first tile requests and the WebGL context start now, before the job is read.
  const early = !local && api && tileOptions.enabled ? prefetchTiles(api, id) : undefined;
  const shell = viewShell(root, {
    title: `Job ${id}`,
    loading: 'Loading…',
    canvasLabel: 'Stipple drawing: drag to orbit, right-drag or arrow keys to pan, wheel or + and − to zoom, Shift+arrows to orbit',
    panelLabel: 'Drawing controls',
    cannotShow: 'Cannot show this job.',
    progressBar: true,
  });
  const { status, bar, readout, panel, fail } = shell;
  let early3d: StippleRenderer | Error;
  try {
    early3d = adoptRenderer(shell.canvas, settings);
    performance.mark('stipple:renderer');
  } catch (e) {
    early3d = e as Error;
  }
  const canvas = early3d instanceof Error ? shell.canvas : early3d.canvas;

  let renderer: StippleRenderer | null = null;
  const view = new OrbitView();
  const { camera, target } = view;
  let shown = false;
  let meshPending = false; // streamed tiles: mesh.drc (the depth pass) still on its way
  const boxCentre = new THREE.Vector3(); // the centre and farthest-point radius the server's camera uses
  let farthestRadius = 1;
  let dirty = true;
  let lastStats: FrameStats = { points: 0, ranges: 0, total: 0 };
  const frameTimes: number[] = [];
  let raf = 0;
  let lastFrame = 0;

  const cameraState = (): CameraState => view.state();

  const applyCamera = (c: CameraState) => {
    view.place(c);
    updateClip();
    dirty = true;
  };

  const updateClip = () => {
    view.clip();
    camera.updateProjectionMatrix();
  };

  const url = new HashSaver(() => {
    const q = new URLSearchParams(serializeViewState(settings, cameraState()));
    serializeColourSettings(colourSettings, q);
    serializeTileOptions(tileOptions, q);
    if (!refineEnabled(query)) q.set('refine', '0');
    return `#/${local ? 'local' : `jobs/${id}`}?${q.toString()}`;
  });
  const saveUrl = () => url.save();

  const resize = () => {
    if (view.fit(canvas)) {
      camera.updateProjectionMatrix();
      dirty = true;
    }
  };

  const draw = (): FrameStats => {
    if (!renderer) return lastStats;
    resize();
    updateClip();
    lastStats = renderer.render(camera, settings);
    // Streamed tiles: ready once the first view is complete (its tiles resident, the depth pass in).
    if (window.stippler && !window.stippler.ready && shown && !meshPending && (window.stippler.tiles?.()?.idle ?? true)) window.stippler.ready = true;
    return lastStats;
  };

  const fps = () => {
    if (frameTimes.length < 2) return 0;
    const span = frameTimes[frameTimes.length - 1] - frameTimes[0];
    return span > 0 ? ((frameTimes.length - 1) * 1000) / span : 0;
  };

  const loop = (t: number) => {
    raf = requestAnimationFrame(loop);
    if (!dirty || !renderer) return;
    dirty = false;
    draw();
    // fps over the frames of the current interaction (a gap > 0.5 s starts a new measurement).
    if (t - lastFrame > 500) frameTimes.length = 0;
    lastFrame = t;
    frameTimes.push(t);
    if (frameTimes.length > 30) frameTimes.shift();
    const f = fps();
    readout.textContent = `${lastStats.points.toLocaleString('en-US')} of ${lastStats.total.toLocaleString('en-US')} points drawn${f > 0 ? ` · ${f.toFixed(0)} fps` : ''}`;
  };

  window.stippler = {
    ready: false,
    error: null,
    stats: () => ({ ...lastStats, fps: fps(), width: canvas.width, height: canvas.height }),
    renderNow: () => draw(),
    coverage: (x, y, w, hh) => (renderer ? renderer.coverage(x, y, w, hh, settings) : 0),
    ...cameraHook(cameraState, applyCamera, saveUrl),
    setTarget: (p) => {
      const c = cameraState();
      target.set(...p);
      applyCamera(c);
    },
    settings: () => ({ ...settings }),
    set: (patch) => {
      settings = { ...settings, ...patch };
      syncPanel();
      dirty = true;
      saveUrl();
    },
    setLod: (enabled) => {
      if (renderer) renderer.lod = enabled;
      dirty = true;
    },
    frameTime: (frames) => {
      if (!renderer) return 0;
      draw();
      renderer.finish();
      const t0 = performance.now();
      for (let i = 0; i < frames; ++i) draw();
      renderer.finish();
      return (performance.now() - t0) / frames;
    },
  };

  // ---- Controls panel ----
  const syncers: (() => void)[] = [];
  const range = (key: keyof ViewerSettings, label: string, min: number, max: number, step: number, fmt: (v: number) => string) => {
    const input = h('input', { type: 'range', min, max, step, name: key, value: String(settings[key]) });
    const out = h('output', { text: fmt(settings[key] as number) });
    input.addEventListener('input', () => {
      settings = { ...settings, [key]: Number(input.value) };
      out.textContent = fmt(settings[key] as number);
      dirty = true;
      saveUrl();
    });
    syncers.push(() => {
      input.value = String(settings[key]);
      out.textContent = fmt(settings[key] as number);
    });
    return field(label, input, out);
  };
  const check = (key: 'silhouettes' | 'edges', label: string) => {
    const input = h('input', { type: 'checkbox', name: key });
    input.checked = settings[key];
    input.addEventListener('change', () => {
      settings = { ...settings, [key]: input.checked };
      dirty = true;
      saveUrl();
    });
    syncers.push(() => (input.checked = settings[key]));
    return h('label', { class: 'check' }, input, h('span', { text: label }));
  };
  const color = (key: 'stippleColor' | 'paperColor', label: string) => {
    const input = h('input', { type: 'color', name: key, value: settings[key] });
    input.addEventListener('input', () => {
      settings = { ...settings, [key]: input.value };
      dirty = true;
      saveUrl();
    });
    syncers.push(() => (input.value = settings[key]));
    return field(label, input);
  };
  const layer = h('select', { name: 'layer' }, h('option', { value: 'opaque', text: 'Opaque stipples over the depth pass' }), h('option', { value: 'transparent', text: 'Transparent layer (see inside)' }));
  layer.value = settings.layer;
  layer.addEventListener('change', () => {
    settings = { ...settings, layer: layer.value === 'transparent' ? 'transparent' : 'opaque' };
    dirty = true;
    saveUrl();
  });
  syncers.push(() => (layer.value = settings.layer));
  const exporter = exportMenu({
    id,
    canvas,
    draw: () => void draw(),
    viewUrl: api && !local ? (file, q) => api.url(`/v1/jobs/${encodeURIComponent(id)}/${file}?${q}`) : null,
    camera: () => {
      // The server orbits the bounding sphere's centre; its radius is to the farthest point.
      const off = camera.position.clone().sub(boxCentre);
      const dist = Math.max(off.length(), 1e-12);
      return { azimuth: (Math.atan2(off.x, off.z) * 180) / Math.PI, elevation: (Math.asin(Math.max(-1, Math.min(1, off.y / dist))) * 180) / Math.PI, distance: dist / farthestRadius, fov: VIEW_FOV };
    },
    settings: () => settings,
    onError: fail,
  });
  const resetBtn = h('button', { type: 'button', text: 'Reset view' });
  resetBtn.addEventListener('click', () => {
    applyCamera(parseCamera(new URLSearchParams()));
    saveUrl();
  });
  const syncPanel = () => syncers.forEach((f) => f());
  const deg = (v: number) => `${v.toFixed(0)}°`;
  panel.append(
    h('fieldset', {}, h('legend', { text: 'Light' }), range('lightAzimuth', 'Direction (left–right)', -180, 180, 1, deg), range('lightElevation', 'Height', -90, 90, 1, deg), range('darkness', 'Darkness', 0.2, 5, 0.05, (v) => v.toFixed(2))),
    h('fieldset', {}, h('legend', { text: 'Stipples' }), range('maxSize', 'Maximum stipple size', 0.5, 16, 0.25, (v) => `${v.toFixed(2)} px`), range('saturation', 'Saturation cap', 0, 1, 0.01, (v) => `${Math.round(v * 100)}%`), color('stippleColor', 'Stipple colour'), color('paperColor', 'Paper colour')),
    h('fieldset', {}, h('legend', { text: 'Detail' }), check('silhouettes', 'Silhouettes'), check('edges', 'Sharp edges'), range('edgeAngle', 'Edge angle', 5, 120, 1, deg), field('Layer style', layer)),
    colourControls(colourSettings, (c) => {
      colourSettings = c;
      if (renderer) renderer.colourSettings = c;
      dirty = true;
      saveUrl();
    }),
    exporter,
    h('div', { class: 'actions' }, resetBtn),
  );

  // ---- Loading ----
  let stopWatch: (() => void) | null = null;
  let cancelled = false;
  const start = async (job: Job) => {
    if (onScene && api && !local) {
      // An event stream's job may carry no result: read it once to tell a scene job.
      const full = job.result?.files ? job : await api.getJob(id).catch(() => job);
      if (cancelled) return;
      if (isSceneJob(full)) {
        early?.abort.abort();
        return onScene(full);
      }
    }
    status.textContent = 'Loading the stipple hierarchy…';
    bar.hidden = true;
    try {
      // Tiles first (issue 13): draw the root tile at once, the mesh's depth pass when it arrives.
      const stream = local || !api || !tileOptions.enabled ? null : await openTileStream(api, id, tileOptions.budget, refineEnabled(query), early).catch((e: Error) => (console.warn(`tiles: ${e.message}; reading hierarchy.drc`), null));
      if (stream && !cancelled) {
        meshPending = true;
        show(tileSource(stream.streamer), null, job);
        stream.whole.catch((e: Error) => fail(e.message));
        // Without mesh.drc the stipples still show (no depth pass), as for a local hierarchy.
        const mesh = await api!.fetchResult(id, 'mesh.drc').then((b) => decodeMeshInWorker(b))
          .catch((e: Error) => (console.warn(`mesh.drc: ${e.message}`), null)).finally(() => ((meshPending = false), (dirty = true)));
        if (cancelled || !renderer || !mesh) return;
        renderer.setMesh(mesh);
        dirty = true;
        return;
      }
      const [hb, mb] = local
        ? [local.hierarchy, local.mesh]
        : await Promise.all([api!.fetchResult(id, 'hierarchy.drc'), api!.fetchResult(id, 'mesh.drc')]);
      const [hier, mesh] = await Promise.all([decodeHierarchyInWorker(hb), mb ? decodeMeshInWorker(mb) : Promise.resolve(null)]);
      if (cancelled) return;
      show(hierarchySource(hier), mesh, job);
    } catch (e) {
      fail(e instanceof Error ? e.message : String(e));
    }
  };
  const show = (hier: PointSource, mesh: DecodedMesh | null, job: Job) => {
    if (early3d instanceof Error) return fail(early3d.message);
    renderer = early3d;
    performance.mark('stipple:show');
    hier.install(renderer);
    if (hier.streamer) hier.streamer.onChange = () => (dirty = true);
    if (window.stippler) window.stippler.tiles = () => hier.streamer?.stats() ?? null;
    if (window.stippler && hier.streamer) window.stippler.setTileCulling = (on) => ((hier.streamer!.chunkCulling = on), (dirty = true));
    renderer.colourSettings = colourSettings;
    // The prefix LOD needs radius order; an unsorted file is still shown, every point drawn.
    if (!hier.sorted) renderer.lod = false;
    if (mesh) renderer.setMesh(mesh);
    const min = new THREE.Vector3(...hier.bboxMin);
    const max = new THREE.Vector3(...hier.bboxMax);
    for (let i = 0; mesh && i < mesh.position.length; i += 3) {
      min.min(new THREE.Vector3(mesh.position[i], mesh.position[i + 1], mesh.position[i + 2]));
      max.max(new THREE.Vector3(mesh.position[i], mesh.position[i + 1], mesh.position[i + 2]));
    }
    target.copy(min).add(max).multiplyScalar(0.5);
    view.radius = Math.max(max.distanceTo(min) / 2, 1e-6);
    boxCentre.copy(target);
    farthestRadius = farthestFrom(boxCentre, hier.position, mesh?.position ?? null);
    const controls = view.attach(canvas, () => {
      dirty = true;
      saveUrl();
    });
    controls.enableDamping = false;
    controls.zoomSpeed = 1.2;
    controls.minDistance = view.radius * 0.05;
    controls.maxDistance = view.radius * 100;
    canvas.addEventListener('keydown', (e) => {
      if (e.key === '+' || e.key === '=' || e.key === '-' || e.key === '_') {
        const c = cameraState();
        applyCamera({ ...c, distance: Math.min(100, Math.max(0.05, c.distance * (e.key === '+' || e.key === '=' ? 1 / 1.15 : 1.15))) });
        saveUrl();
        e.preventDefault();
      }
    });
    applyCamera(initialCamera);
    const title = typeof job.options?.points === 'number' ? ` (${Number(job.options.points).toLocaleString('en-US')} target points)` : '';
    const what = local ? local.name : `Job ${id}${title}`;
    const tris = hier.streamer ? 'streamed tiles' : mesh ? `${(mesh.index.length / 3).toLocaleString('en-US')} triangles` : 'no mesh.drc (no depth pass)';
    const warn = hier.sorted ? '' : ' Warning: radii are not sorted largest first, so every point is drawn (no LOD).';
    status.textContent = `${what}: ${hier.count.toLocaleString('en-US')} points, ${hier.levels} levels, ${tris}.${warn}`;
    disposers.push(
      observeResize(canvas, () => {
        dirty = true;
      }),
    );
    raf = requestAnimationFrame(loop);
    shown = true;
    draw();
  };

  void (async () => {
    if (local || !api) return start({ id, status: 'succeeded' });
    try {
      const job = await api.getJob(id);
      if (job.status === 'succeeded') return start(job);
      if (isTerminal(job.status)) return fail(jobErrorMessage(job));
      status.textContent = `Job ${id} is ${job.status}…`;
      bar.hidden = false;
      stopWatch = api.watchJob(
        id,
        (j) => {
          bar.value = Math.max(Number(bar.value), overallProgress(j));
          status.textContent = `Job ${id} is ${j.status}${j.progress?.stage ? ` (${j.progress.stage})` : ''}…`;
          if (j.status === 'succeeded') void start(j);
          else if (isTerminal(j.status)) fail(jobErrorMessage(j));
        },
        (e) => fail(e.message),
      );
    } catch (e) {
      fail(e instanceof ApiError && e.status === 404 ? `No job ${id} on this server` : (e as Error).message);
    }
  })();

  return () => {
    cancelled = true;
    early?.abort.abort();
    if (!renderer && !(early3d instanceof Error)) early3d.dispose();
    stopWatch?.();
    closeView(raf, [url, view, renderer], disposers);
  };
}
