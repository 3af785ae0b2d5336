// Opens the refinement blocks of a job (GET /v1/jobs/{id}/refine/index.json) for a tile streamer,
// in the background: the first stipples never wait for it. A server without them (404), one that
// cannot refine this job (4xx), or a malformed index leave the streamer without refinement; a busy
// server (503) is asked again after its Retry-After, a few times.
import { problemFromResponse, type ApiClient } from '../api';
import { decodeTileInWorker } from '../draco/client';
import { parseRefineIndex } from './refine';
import { RefineStreamer } from './refine_stream';
import type { TileStreamer } from './streamer';

// URL key `refine=0` (or false): the tiles alone, no finer levels on demand.
export function refineEnabled(q: URLSearchParams): boolean {
  const v = q.get('refine');
  return !(v === '0' || v === 'false');
}

const retryAfterMs = (r: Response) => {
  const s = Number(r.headers.get('Retry-After'));
  return 1000 * (Number.isFinite(s) && s > 0 ? Math.min(s, 30) : 1);
};

export async function openRefineStream(api: ApiClient, id: string, s: TileStreamer, attempts = 10): Promise<RefineStreamer | null> {
  const base = `/v1/jobs/${encodeURIComponent(id)}/refine/`;
  try {
    for (let i = 0; i < attempts; ++i) {
      const res = await fetch(api.url(`${base}index.json`));
      if (res.status === 503) {
        await new Promise((done) => setTimeout(done, retryAfterMs(res)));
        continue;
      }
      if (!res.ok) return null;
      const index = parseRefineIndex(await res.json());
      const fetchBlock = async (block: string, signal: AbortSignal) => {
        const r = await fetch(api.url(`${base}${block}.drc`), { signal });
        if (r.status === 204) return null;
        if (r.status === 503) return { retryAfterMs: retryAfterMs(r) };
        if (!r.ok) throw await problemFromResponse(r);
        return r.arrayBuffer();
      };
      const refine = new RefineStreamer(index, fetchBlock, decodeTileInWorker);
      refine.onChange = () => s.onChange();
      s.refine = refine;
      s.onChange();
      return refine;
    }
  } catch (e) {
    console.warn('refine/index.json:', e instanceof Error ? e.message : e);
  }
  return null;
}
