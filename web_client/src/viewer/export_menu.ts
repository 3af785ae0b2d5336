// The viewer's export menu: PNG of the canvas as shown, PNG at any size (up to the server's 2048
// px) and SVG / PDF of the current view from the server's preview.png, view.svg and view.pdf
// routes, with the viewer's camera and style turned into their query parameters
// (proto/openapi.yaml). The server's camera orbits the bounding sphere (centre of the box, radius
// to the farthest point) and looks at its centre: a panned view is exported un-panned.
import type { ViewerSettings } from '../options';
import { h } from '../pages/dom';

export interface ExportCamera {
  azimuth: number; // degrees
  elevation: number; // degrees
  distance: number; // eye to the bounding sphere's centre, in the server's sphere radii
  fov: number; // vertical, degrees
}

const SERVER_MAX = 2048;
const SERVER_MIN = 16;

const clamp = (v: number, lo: number, hi: number) => Math.min(hi, Math.max(lo, v));
const num = (v: number) => String(Number(v.toFixed(4)));

// The width and height the server renders for a canvas of w x h: same aspect, within its limits.
export function serverSize(w: number, hh: number): [number, number] {
  const scale = Math.min(1, SERVER_MAX / Math.max(w, hh));
  return [clamp(Math.round(w * scale), SERVER_MIN, SERVER_MAX), clamp(Math.round(hh * scale), SERVER_MIN, SERVER_MAX)];
}

// The query of the server's view routes for this camera and style (colours are not parameters).
export function viewQuery(cam: ExportCamera, s: ViewerSettings, width: number, height: number): URLSearchParams {
  const az = (s.lightAzimuth * Math.PI) / 180;
  const el = (s.lightElevation * Math.PI) / 180;
  // The viewer's light is camera-relative (renderer.ts lightDirection): view space, as the server's.
  const light = [Math.cos(el) * Math.sin(az), Math.sin(el), Math.cos(el) * Math.cos(az)];
  const q = new URLSearchParams({
    width: String(width),
    height: String(height),
    azimuth: num(((((cam.azimuth + 180) % 360) + 360) % 360) - 180),
    elevation: num(clamp(cam.elevation, -89.9, 89.9)),
    distance: num(clamp(cam.distance, 1.05, 100)),
    fov: num(clamp(cam.fov, 5, 120)),
    light: light.map(num).join(','),
    'max-size': num(clamp(s.maxSize, 0.25, 32)),
    saturation: num(s.saturation),
    gamma: num(clamp(1 / s.darkness, 0.05, 20)), // the viewer sets u_gamma = 1 / darkness
    'edge-angle': num(clamp(s.edgeAngle, 1, 179)),
  });
  if (s.silhouettes) q.set('silhouettes', '1');
  if (s.edges) q.set('edges', '1');
  if (s.layer === 'transparent') q.set('transparent', '1');
  return q;
}

function download(href: string, name: string, revoke: boolean) {
  const a = h('a', { href, download: name });
  document.body.append(a);
  a.click();
  setTimeout(() => {
    if (revoke) URL.revokeObjectURL(a.href);
    a.remove();
  }, 1000);
}

export interface ExportMenuOptions {
  id: string;
  canvas: HTMLCanvasElement;
  draw: () => void; // renders the current frame into the canvas
  // URL of a server view file (preview.png, view.svg, view.pdf) with a query; null without a server.
  viewUrl: ((file: string, query: URLSearchParams) => string) | null;
  camera: () => ExportCamera;
  settings: () => ViewerSettings;
  onError: (message: string) => void;
}

export function exportMenu(o: ExportMenuOptions): HTMLElement {
  const png = h('button', { type: 'button', class: 'primary', text: 'Export PNG' });
  png.addEventListener('click', () => {
    o.draw();
    o.canvas.toBlob((blob) => blob && download(URL.createObjectURL(blob), `stipple-${o.id}.png`, true), 'image/png');
  });
  const width = h('input', { type: 'number', name: 'export-width', min: SERVER_MIN, max: SERVER_MAX, step: 1, value: '2048', 'aria-label': 'PNG width in pixels' });
  const fromServer = async (file: string, name: string, w?: number) => {
    if (!o.viewUrl) return;
    const [cw, ch] = [o.canvas.width, o.canvas.height];
    const [sw, sh] = w ? serverSize(w, Math.round((w * ch) / Math.max(cw, 1))) : serverSize(cw, ch);
    try {
      const res = await fetch(o.viewUrl(file, viewQuery(o.camera(), o.settings(), sw, sh)));
      if (!res.ok) throw new Error(`${file}: ${res.status} ${(await res.json().catch(() => null))?.detail ?? res.statusText}`);
      download(URL.createObjectURL(await res.blob()), name, true);
    } catch (e) {
      o.onError(e instanceof Error ? e.message : String(e));
    }
  };
  const sized = h('button', { type: 'button', text: 'Server PNG at width' });
  sized.addEventListener('click', () => void fromServer('preview.png', `stipple-${o.id}-${width.value}.png`, clamp(Number(width.value) || SERVER_MAX, SERVER_MIN, SERVER_MAX)));
  const svg = h('button', { type: 'button', text: 'Export SVG' });
  svg.addEventListener('click', () => void fromServer('view.svg', `stipple-${o.id}.svg`));
  const pdf = h('button', { type: 'button', text: 'Export PDF' });
  pdf.addEventListener('click', () => void fromServer('view.pdf', `stipple-${o.id}.pdf`));
  for (const b of [sized, svg, pdf, width]) b.disabled = !o.viewUrl;
  const title = o.viewUrl ? 'Rendered by the server for the current view' : 'Needs a server (not for local files)';
  return h('fieldset', { class: 'export', title }, h('legend', { text: 'Export' }), png, h('span', { class: 'export-size' }, sized, width), svg, pdf);
}
