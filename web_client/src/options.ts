// Parsing of everything the user types or shares: job options (upload form), the hash route and
// the viewer settings kept in the URL so a view is shareable. Pure functions, unit tested.

// Same bounds as proto/job/job_options.h; the server validates again and has the last word.
export const POINTS_MIN = 100;
export const POINTS_MAX = 20_000_000;
export const POINTS_DEFAULT = 100_000;
// Seeds above 2^53 - 1 cannot travel through a JSON number in the browser without rounding.
export const SEED_MAX = Number.MAX_SAFE_INTEGER;

export interface JobOptionsInput {
  points: number;
  seed: number;
}

export type Parsed<T> = { ok: true; value: T } | { ok: false; error: string };

function parseInteger(text: string, name: string, min: number, max: number): Parsed<number> {
  const t = text.trim().replace(/[_,\s]/g, '');
  if (t === '') return { ok: false, error: `${name} is required` };
  if (!/^[+]?\d+$/.test(t)) return { ok: false, error: `${name} must be a whole number, got "${text.trim()}"` };
  const v = Number(t);
  if (!Number.isSafeInteger(v) || v < min || v > max)
    return { ok: false, error: `${name} must be between ${min.toLocaleString('en-US')} and ${max.toLocaleString('en-US')}` };
  return { ok: true, value: v };
}

// Form fields → job options. Empty seed means the default seed 1.
export function parseJobOptions(fields: { points: string; seed: string }): Parsed<JobOptionsInput> {
  const p = parseInteger(fields.points, 'Target points', POINTS_MIN, POINTS_MAX);
  if (!p.ok) return p;
  const seedText = fields.seed.trim() === '' ? '1' : fields.seed;
  const s = parseInteger(seedText, 'Seed', 0, SEED_MAX);
  if (!s.ok) return s;
  return { ok: true, value: { points: p.value, seed: s.value } };
}

export const MESH_EXTENSIONS = ['obj', 'ply', 'stl', 'off', 'gltf', 'glb'] as const;
export type MeshFormat = (typeof MESH_EXTENSIONS)[number];

// File name → mesh format by extension (case-insensitive); an error names the file.
export function meshFormatOf(fileName: string): Parsed<MeshFormat> {
  const m = /\.([A-Za-z0-9]+)$/.exec(fileName);
  const ext = m ? m[1].toLowerCase() : '';
  if ((MESH_EXTENSIONS as readonly string[]).includes(ext)) return { ok: true, value: ext as MeshFormat };
  return { ok: false, error: `${fileName}: unsupported file type (use OBJ, PLY, STL, OFF, glTF or GLB)` };
}

// ---- Routes ---------------------------------------------------------------------------------

export type Route =
  | { page: 'upload' }
  | { page: 'jobs' }
  | { page: 'viewer'; id: string; query: URLSearchParams }
  | { page: 'local'; query: URLSearchParams }
  | { page: 'notfound'; path: string };

const JOB_ID = /^[A-Za-z0-9_-]{1,128}$/;

// location.hash → route: '#/', '#/jobs', '#/jobs/{id}?view-state', '#/local?view-state'.
export function parseRoute(hash: string): Route {
  let h = hash.startsWith('#') ? hash.slice(1) : hash;
  if (h === '') h = '/';
  const q = h.indexOf('?');
  const path = q >= 0 ? h.slice(0, q) : h;
  const query = new URLSearchParams(q >= 0 ? h.slice(q + 1) : '');
  const parts = path.split('/').filter((s) => s !== '');
  if (parts.length === 0) return { page: 'upload' };
  if (parts[0] === 'jobs' && parts.length === 1) return { page: 'jobs' };
  if (parts[0] === 'local' && parts.length === 1) return { page: 'local', query };
  if (parts[0] === 'jobs' && parts.length === 2 && JOB_ID.test(parts[1]))
    return { page: 'viewer', id: parts[1], query };
  return { page: 'notfound', path };
}

// ---- Viewer settings ------------------------------------------------------------------------

export type LayerStyle = 'opaque' | 'transparent';

export interface ViewerSettings {
  lightAzimuth: number; // degrees, around the view's up axis; 0 = from the camera
  lightElevation: number; // degrees above the view's horizontal plane
  darkness: number; // gamma of the tone curve, > 1 darkens mid tones
  maxSize: number; // maximum stipple diameter, pixels
  saturation: number; // cap of the desired tone in [0, 1]
  silhouettes: boolean;
  edges: boolean;
  edgeAngle: number; // degrees, dihedral angle above which an edge is sharp
  stippleColor: string; // #rrggbb
  paperColor: string; // #rrggbb
  layer: LayerStyle;
}

export const defaultViewerSettings: ViewerSettings = {
  lightAzimuth: -35,
  lightElevation: 40,
  darkness: 1.0,
  maxSize: 3, // proto/shaders/README.md default (same as the worker's previews)
  saturation: 0.6, // README default
  silhouettes: false,
  edges: false,
  edgeAngle: 40,
  stippleColor: '#1a1a1a',
  paperColor: '#fbf8f0',
  layer: 'opaque',
};

export interface CameraState {
  azimuth: number; // degrees
  elevation: number; // degrees, clamped to (-89, 89)
  distance: number; // in bounding-sphere radii from the target
}

interface NumSpec {
  key: string;
  field: keyof ViewerSettings;
  min: number;
  max: number;
}

const NUMS: NumSpec[] = [
  { key: 'laz', field: 'lightAzimuth', min: -180, max: 180 },
  { key: 'lel', field: 'lightElevation', min: -90, max: 90 },
  { key: 'dark', field: 'darkness', min: 0.2, max: 5 },
  { key: 'size', field: 'maxSize', min: 0.5, max: 32 },
  { key: 'sat', field: 'saturation', min: 0, max: 1 },
  { key: 'eang', field: 'edgeAngle', min: 1, max: 179 },
];

const clamp = (v: number, lo: number, hi: number) => Math.min(hi, Math.max(lo, v));
const COLOR = /^#?([0-9a-fA-F]{6})$/;

// URL query → settings; missing or malformed values fall back to the defaults, numbers are
// clamped to their range (a shared link never breaks the viewer).
export function parseViewerSettings(q: URLSearchParams): ViewerSettings {
  const s: ViewerSettings = { ...defaultViewerSettings };
  for (const n of NUMS) {
    const raw = q.get(n.key);
    if (raw === null || raw.trim() === '') continue;
    const v = Number(raw);
    if (Number.isFinite(v)) (s[n.field] as number) = clamp(v, n.min, n.max);
  }
  const bool = (k: string, d: boolean) => {
    const v = q.get(k);
    return v === null ? d : v === '1' || v === 'true' || v === 'on';
  };
  s.silhouettes = bool('sil', s.silhouettes);
  s.edges = bool('edges', s.edges);
  const color = (k: string, d: string) => {
    const m = COLOR.exec(q.get(k) ?? '');
    return m ? `#${m[1].toLowerCase()}` : d;
  };
  s.stippleColor = color('ink', s.stippleColor);
  s.paperColor = color('paper', s.paperColor);
  const layer = q.get('layer');
  if (layer === 'opaque' || layer === 'transparent') s.layer = layer;
  return s;
}

// 3.5 bounding radii: the bounding sphere (half angle asin(1/3.5) = 16.6°) fits the 35° field of view.
export const defaultCamera: CameraState = { azimuth: 30, elevation: 20, distance: 3.5 };

export function parseCamera(q: URLSearchParams): CameraState {
  const c = { ...defaultCamera };
  const num = (k: string) => {
    const v = Number(q.get(k) ?? 'x');
    return q.get(k) !== null && Number.isFinite(v) ? v : null;
  };
  const az = num('az');
  const el = num('el');
  const d = num('dist');
  if (az !== null) c.azimuth = ((((az + 180) % 360) + 360) % 360) - 180;
  if (el !== null) c.elevation = clamp(el, -89, 89);
  if (d !== null) c.distance = clamp(d, 0.05, 100);
  return c;
}

const round = (v: number, digits: number) => Number(v.toFixed(digits));

// Settings + camera → query string; only non-default settings are written, so links stay short.
export function serializeViewState(s: ViewerSettings, c: CameraState): string {
  const q = new URLSearchParams();
  q.set('az', String(round(c.azimuth, 1)));
  q.set('el', String(round(c.elevation, 1)));
  q.set('dist', String(round(c.distance, 3)));
  for (const n of NUMS) {
    if (s[n.field] !== defaultViewerSettings[n.field]) q.set(n.key, String(round(s[n.field] as number, 3)));
  }
  if (s.silhouettes !== defaultViewerSettings.silhouettes) q.set('sil', s.silhouettes ? '1' : '0');
  if (s.edges !== defaultViewerSettings.edges) q.set('edges', s.edges ? '1' : '0');
  if (s.stippleColor !== defaultViewerSettings.stippleColor) q.set('ink', s.stippleColor.slice(1));
  if (s.paperColor !== defaultViewerSettings.paperColor) q.set('paper', s.paperColor.slice(1));
  if (s.layer !== defaultViewerSettings.layer) q.set('layer', s.layer);
  return q.toString();
}
