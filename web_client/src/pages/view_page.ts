// Plumbing shared by the mesh viewer (pages/viewer.ts) and the scene viewer (pages/scene_viewer.ts):
// the page's elements and its error report, the orbit camera about the subject's centre, the view
// state kept in the URL, and the canvas's resize observer.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import type { CameraState } from '../options';
import { h } from './dom';
import type { ViewerHook } from './viewer';

export const VIEW_FOV = 35; // degrees, vertical (the server's preview camera uses the same)

export interface ViewShell {
  status: HTMLParagraphElement;
  errorBox: HTMLParagraphElement;
  bar: HTMLProgressElement; // in the page only with progressBar
  canvas: HTMLCanvasElement;
  readout: HTMLOutputElement;
  panel: HTMLFormElement;
  // Shows msg as the page's error (and in window.stippler.error for tests).
  fail: (msg: string) => void;
}

export interface ViewShellOptions {
  title: string; // the page's (screen-reader) heading
  loading: string; // the status line until the subject is shown
  canvasLabel: string;
  panelLabel: string;
  cannotShow: string; // the status line after an error
  progressBar: boolean; // a job progress bar under the status line
}

// Replaces root's content with a viewer page: heading, status, [progress bar,] error box, the
// canvas with its readout, and the controls form (never submitted).
export function viewShell(root: HTMLElement, o: ViewShellOptions): ViewShell {
  const status = h('p', { class: 'status', role: 'status', 'aria-live': 'polite', text: o.loading });
  const errorBox = h('p', { class: 'error', role: 'alert', hidden: true });
  const bar = h('progress', { max: 1, value: 0, class: 'bar', 'aria-label': 'Job progress', hidden: true });
  const canvas = h('canvas', { class: 'view', tabindex: 0, 'aria-label': o.canvasLabel });
  const readout = h('output', { class: 'readout', 'aria-live': 'off', text: '' });
  const panel = h('form', { class: 'panel', 'aria-label': o.panelLabel });
  panel.addEventListener('submit', (e) => e.preventDefault());
  root.replaceChildren(
    h('section', { class: 'viewer' }, h('h1', { class: 'sr-only', text: o.title }), status, o.progressBar ? bar : null, errorBox, h('div', { class: 'viewer-body' }, h('div', { class: 'stage' }, canvas, readout), panel)),
  );
  const fail = (msg: string) => {
    errorBox.textContent = msg;
    errorBox.hidden = false;
    status.textContent = o.cannotShow;
    if (window.stippler) window.stippler.error = msg;
  };
  return { status, errorBox, bar, canvas, readout, panel, fail };
}

// A perspective camera orbiting `target` at distances measured in `radius` (the subject's
// half-diagonal), with OrbitControls once attached.
export class OrbitView {
  readonly camera = new THREE.PerspectiveCamera(VIEW_FOV, 1, 0.01, 100);
  readonly target = new THREE.Vector3();
  radius = 1;
  controls: OrbitControls | null = null;

  // The camera as azimuth/elevation (degrees) about the target and distance in radii.
  state(): CameraState {
    const off = this.camera.position.clone().sub(this.target);
    const dist = off.length();
    return {
      azimuth: (Math.atan2(off.x, off.z) * 180) / Math.PI,
      elevation: (Math.asin(Math.max(-1, Math.min(1, off.y / Math.max(dist, 1e-12)))) * 180) / Math.PI,
      distance: dist / this.radius,
    };
  }

  // Puts the camera at c, looking at the target; the controls follow.
  place(c: CameraState): void {
    const az = (c.azimuth * Math.PI) / 180;
    const el = (c.elevation * Math.PI) / 180;
    const d = c.distance * this.radius;
    const t = this.target;
    this.camera.position.set(t.x + d * Math.cos(el) * Math.sin(az), t.y + d * Math.sin(el), t.z + d * Math.cos(el) * Math.cos(az));
    this.camera.lookAt(t);
    this.controls?.update();
  }

  // Near and far planes about the subject's sphere (the projection matrix is not updated).
  clip(): void {
    const d = this.camera.position.distanceTo(this.target);
    this.camera.near = Math.max(this.radius * 1e-3, (d - this.radius) * 0.5);
    this.camera.far = d + this.radius * 2;
  }

  // Sizes the canvas's buffer to its CSS size (device pixels, at most 2 per CSS pixel) and the
  // camera's aspect to it; true when it changed.
  fit(canvas: HTMLCanvasElement): boolean {
    const dpr = Math.min(window.devicePixelRatio || 1, 2);
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
    const hh = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width === w && canvas.height === hh) return false;
    canvas.width = w;
    canvas.height = hh;
    this.camera.aspect = w / hh;
    return true;
  }

  // Mouse, wheel, touch and arrow-key orbiting on canvas; onChange after every move.
  attach(canvas: HTMLCanvasElement, onChange: () => void): OrbitControls {
    const controls = new OrbitControls(this.camera, canvas);
    controls.target.copy(this.target);
    controls.listenToKeyEvents(canvas);
    controls.addEventListener('change', onChange);
    this.controls = controls;
    return controls;
  }

  dispose(): void {
    this.controls?.dispose();
  }
}

// Keeps location.hash at hashOf() (replaceState, 300 ms after the last save()).
export class HashSaver {
  private timer: ReturnType<typeof setTimeout> | null = null;
  constructor(private readonly hashOf: () => string) {}

  save(): void {
    if (this.timer) clearTimeout(this.timer);
    this.timer = setTimeout(() => {
      const hash = this.hashOf();
      if (location.hash !== hash) history.replaceState(null, '', hash);
    }, 300);
  }

  // Drops a pending write.
  dispose(): void {
    if (this.timer) clearTimeout(this.timer);
  }
}

// The hook's camera members (window.stippler.camera / setCamera) over a page's camera.
export function cameraHook(state: () => CameraState, apply: (c: CameraState) => void, saveUrl: () => void): Pick<ViewerHook, 'camera' | 'setCamera'> {
  return {
    camera: state,
    setCamera: (c) => {
      apply({ ...state(), ...c });
      saveUrl();
    },
  };
}

// A page's teardown: the frame loop stopped, then each part disposed in order (the URL saver, the
// orbit view, the renderer), the disposers run and window.stippler removed.
export function closeView(raf: number, parts: ({ dispose: () => void } | null)[], disposers: (() => void)[]): void {
  cancelAnimationFrame(raf);
  for (const p of parts) p?.dispose();
  disposers.forEach((f) => f());
  if (window.stippler) delete window.stippler;
}

// Calls onResize whenever canvas changes size; returns the disconnect.
export function observeResize(canvas: HTMLCanvasElement, onResize: () => void): () => void {
  const ro = new ResizeObserver(onResize);
  ro.observe(canvas);
  return () => ro.disconnect();
}
