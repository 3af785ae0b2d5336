// Client of the stipple-server HTTP API (/v1, proto/openapi.yaml). Every non-2xx answer becomes
// an ApiError carrying the server's RFC 9457 problem (title, detail), so pages can show `detail`.
import type { JobOptionsInput } from './options';

export type JobStatus = 'queued' | 'running' | 'succeeded' | 'failed' | 'canceled';

export interface Problem {
  type?: string;
  title?: string;
  status?: number;
  detail?: string;
  fault?: string;
}

export interface Job {
  id: string;
  status: JobStatus;
  progress?: { stage?: string; fraction?: number };
  created?: string | number;
  started?: string | number;
  finished?: string | number;
  attempts?: number;
  options?: Record<string, unknown>;
  result?: { points?: number; levels?: number; [k: string]: unknown } | null;
  error?: Problem | null;
  links?: Record<string, string>;
}

export interface JobPage {
  jobs: Job[];
  next: string | null; // cursor for `after`, null on the last page
}

export class ApiError extends Error {
  readonly status: number;
  readonly title: string;
  readonly detail: string;
  readonly type: string;

  constructor(status: number, title: string, detail: string, type = 'about:blank') {
    super(detail || title || `HTTP ${status}`);
    this.name = 'ApiError';
    this.status = status;
    this.title = title;
    this.detail = detail;
    this.type = type;
  }
}

// A failed response → ApiError. Uses the problem+json body when there is one; otherwise the body
// text (first line, bounded) or the status line, so the user always sees something specific.
export async function problemFromResponse(res: Response): Promise<ApiError> {
  const type = res.headers.get('content-type') ?? '';
  let text: string;
  try {
    text = await res.text();
  } catch {
    text = '';
  }
  if (type.includes('json') && text !== '') {
    try {
      const p = JSON.parse(text) as Problem;
      if (p && typeof p === 'object') {
        const title = typeof p.title === 'string' ? p.title : res.statusText;
        const detail = typeof p.detail === 'string' ? p.detail : '';
        return new ApiError(res.status, title, detail, typeof p.type === 'string' ? p.type : undefined);
      }
    } catch {
      // fall through: a broken JSON body is shown as text
    }
  }
  const line = text.split('\n')[0].trim().slice(0, 300);
  return new ApiError(res.status, res.statusText || `HTTP ${res.status}`, line);
}

// The message a page shows for a failed job: its problem's detail, else title, else a generic one.
export function jobErrorMessage(job: Job): string {
  const e = job.error;
  if (e && typeof e === 'object') return e.detail || e.title || 'the job failed';
  return job.status === 'canceled' ? 'the job was canceled' : 'the job failed';
}

// A scene job (proto/scene-format.md): its result lists scene.json.
export function isSceneJob(job: Job): boolean {
  const files = job.result?.files;
  return !!files && typeof files === 'object' && Object.prototype.hasOwnProperty.call(files, 'scene.json');
}

export function isTerminal(s: JobStatus): boolean {
  return s === 'succeeded' || s === 'failed' || s === 'canceled';
}

type FetchFn = (input: string, init?: RequestInit) => Promise<Response>;

export const RESULT_FILES = ['hierarchy.drc', 'mesh.drc', 'hierarchy.ply', 'stats.json', 'thumbnail.png', 'preview.png'] as const;
export type ResultFile = (typeof RESULT_FILES)[number];

export class ApiClient {
  private readonly base: string;
  private readonly fetchFn: FetchFn;

  // base: origin + prefix without a trailing slash ('' = same origin).
  constructor(base = '', fetchFn?: FetchFn) {
    this.base = base.replace(/\/+$/, '');
    this.fetchFn = fetchFn ?? ((i, init) => fetch(i, init));
  }

  url(path: string): string {
    return `${this.base}${path}`;
  }

  private async request(path: string, init?: RequestInit): Promise<Response> {
    let res: Response;
    try {
      res = await this.fetchFn(this.url(path), init);
    } catch (e) {
      throw new ApiError(0, 'Network error', `cannot reach the server (${(e as Error).message})`);
    }
    if (!res.ok) throw await problemFromResponse(res);
    return res;
  }

  private async json<T>(path: string, init?: RequestInit): Promise<T> {
    const res = await this.request(path, init);
    try {
      return (await res.json()) as T;
    } catch {
      throw new ApiError(res.status, 'Bad response', `${path}: the server's answer is not JSON`);
    }
  }

  // POST /v1/jobs, multipart: `mesh` (file, name kept for its extension) and `options` (JSON).
  async createJob(mesh: Blob, fileName: string, options: JobOptionsInput): Promise<Job> {
    const form = new FormData();
    form.append('mesh', mesh, fileName);
    form.append('options', JSON.stringify({ points: options.points, seed: options.seed }));
    return this.json<Job>('/v1/jobs', { method: 'POST', body: form });
  }

  getJob(id: string): Promise<Job> {
    return this.json<Job>(`/v1/jobs/${encodeURIComponent(id)}`);
  }

  // GET /v1/jobs?limit=&after= (newest first). Accepts {jobs,next}, {items,next_after} or a bare array.
  async listJobs(limit = 50, after?: string): Promise<JobPage> {
    const q = new URLSearchParams({ limit: String(limit) });
    if (after) q.set('after', after);
    const body = await this.json<unknown>(`/v1/jobs?${q}`);
    return normalizeJobPage(body);
  }

  async deleteJob(id: string): Promise<void> {
    await this.request(`/v1/jobs/${encodeURIComponent(id)}`, { method: 'DELETE' });
  }

  resultUrl(id: string, file: ResultFile): string {
    return this.url(`/v1/jobs/${encodeURIComponent(id)}/${file}`);
  }

  async fetchResult(id: string, file: ResultFile): Promise<ArrayBuffer> {
    const res = await this.request(`/v1/jobs/${encodeURIComponent(id)}/${file}`);
    return res.arrayBuffer();
  }

  // A file of a scene result (proto/scene-format.md): scene.json, scene.glb or
  // objects/<k>/<hierarchy.drc|mesh.drc|...>; k is the object's index, never its name.
  async fetchSceneFile(id: string, file: string): Promise<ArrayBuffer> {
    if (!/^(scene\.json|scene\.glb|objects\/[0-9]{1,6}\/(hierarchy\.drc|mesh\.drc|hierarchy\.ply|stats\.json))$/.test(file))
      throw new ApiError(0, 'Bad request', `${file} is not a scene result file`);
    const res = await this.request(`/v1/jobs/${encodeURIComponent(id)}/${file}`);
    return res.arrayBuffer();
  }

  // Follows a job through GET /v1/jobs/{id}/events (server-sent events, each carrying the job or
  // its changed fields as JSON) until it ends; falls back to polling if the stream breaks.
  // Returns a function that stops watching.
  watchJob(id: string, onUpdate: (job: Job) => void, onError: (e: ApiError) => void): () => void {
    let stopped = false;
    let source: EventSource | null = null;
    let timer: ReturnType<typeof setTimeout> | null = null;
    let last: Job | null = null;
    const deliver = (job: Job) => {
      if (stopped) return;
      last = job;
      onUpdate(job);
      if (isTerminal(job.status)) stop();
    };
    const poll = async () => {
      if (stopped) return;
      try {
        deliver(await this.getJob(id));
      } catch (e) {
        if (e instanceof ApiError && e.status === 404) {
          onError(e);
          stop();
          return;
        }
      }
      if (!stopped) timer = setTimeout(() => void poll(), 1000); // poll catches its errors
    };
    const onData = (ev: MessageEvent) => {
      const patch = parseEventData(ev.data, id);
      if (!patch) return;
      deliver(mergeJob(last, patch, id));
    };
    if (typeof EventSource !== 'undefined') {
      source = new EventSource(this.url(`/v1/jobs/${encodeURIComponent(id)}/events`));
      for (const name of ['message', 'job', 'status', 'progress', 'update', 'done', 'end'])
        source.addEventListener(name, onData as EventListener);
      source.addEventListener('deleted', () => {
        onError(new ApiError(404, 'Not Found', `job ${id} was deleted`));
        stop();
      });
      source.onerror = () => {
        // Stream closed or refused: read the state once and keep polling until the job ends.
        source?.close();
        source = null;
        if (!stopped && timer === null) void poll();
      };
    } else {
      void poll();
    }
    const stop = () => {
      stopped = true;
      source?.close();
      source = null;
      if (timer !== null) clearTimeout(timer);
    };
    return stop;
  }
}

export function normalizeJobPage(body: unknown): JobPage {
  if (Array.isArray(body)) return { jobs: body as Job[], next: null };
  if (body && typeof body === 'object') {
    const o = body as Record<string, unknown>;
    const jobs = (Array.isArray(o.jobs) ? o.jobs : Array.isArray(o.items) ? o.items : []) as Job[];
    const nextRaw = o.next ?? o.next_after ?? o.after ?? null;
    const next = typeof nextRaw === 'string' && nextRaw !== '' ? nextRaw : null;
    return { jobs, next };
  }
  throw new ApiError(200, 'Bad response', 'the job list is not a JSON object');
}

// One SSE `data:` payload → a partial job, or null when it is not one of ours.
export function parseEventData(data: unknown, id: string): Partial<Job> | null {
  if (typeof data !== 'string' || data.trim() === '') return null;
  let v: unknown;
  try {
    v = JSON.parse(data);
  } catch {
    return null;
  }
  if (!v || typeof v !== 'object') return null;
  const o = v as Record<string, unknown>;
  const job = (o.job && typeof o.job === 'object' ? o.job : o) as Partial<Job>;
  if (job.id !== undefined && job.id !== id) return null;
  return job;
}

export function mergeJob(prev: Job | null, patch: Partial<Job>, id: string): Job {
  const base: Job = prev ?? { id, status: 'queued' };
  return { ...base, ...patch, id, progress: { ...base.progress, ...patch.progress } };
}

// Overall progress in [0, 1] for the bar: the stage's fraction placed within the pipeline's
// stages (worker/pipeline/pipeline.h names), each weighted by its usual share of the run time
// (relaxation dominates), so the bar moves evenly and never runs backwards between stages.
// An unknown stage shows its own fraction.
const STAGE_WEIGHTS: [string, number][] = [
  ['load', 0.04],
  ['validate', 0.01],
  ['repair', 0.01],
  ['subdivide', 0.04],
  ['patch_hierarchy', 0.08],
  ['relaxation', 0.68],
  ['point_hierarchy', 0.04],
  ['output', 0.07],
  ['preview', 0.03],
];
export function overallProgress(job: Job): number {
  if (job.status === 'succeeded') return 1;
  if (job.status === 'queued') return 0;
  const f = Math.min(1, Math.max(0, Number(job.progress?.fraction ?? 0) || 0));
  const stage = job.progress?.stage ?? '';
  if (stage === 'done') return 1;
  let before = 0;
  for (const [name, w] of STAGE_WEIGHTS) {
    if (name === stage) return Math.min(1, before + w * f);
    before += w;
  }
  return f;
}
