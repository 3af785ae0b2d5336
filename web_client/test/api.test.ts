import { describe, expect, it } from 'vitest';
import { ApiClient, ApiError, jobErrorMessage, mergeJob, normalizeJobPage, overallProgress, parseEventData, problemFromResponse } from '../src/api';

const problem = (status: number, body: object) =>
  new Response(JSON.stringify(body), { status, headers: { 'content-type': 'application/problem+json' } });

describe('API errors', () => {
  it('carries the problem detail of a problem+json answer', async () => {
    const e = await problemFromResponse(problem(422, { type: 'urn:x', title: 'Invalid mesh', status: 422, detail: 'mesh.obj: line 3: bad vertex' }));
    expect(e).toBeInstanceOf(ApiError);
    expect(e.status).toBe(422);
    expect(e.title).toBe('Invalid mesh');
    expect(e.message).toBe('mesh.obj: line 3: bad vertex');
  });

  it('falls back to the title, then to the body text, then to the status line', async () => {
    expect((await problemFromResponse(problem(404, { title: 'Not Found' }))).message).toBe('Not Found');
    const text = await problemFromResponse(new Response('upstream exploded\nstack...', { status: 502, statusText: 'Bad Gateway' }));
    expect(text.message).toBe('upstream exploded');
    const broken = await problemFromResponse(new Response('{not json', { status: 500, statusText: 'Oops', headers: { 'content-type': 'application/json' } }));
    expect(broken.message).toBe('{not json');
    expect((await problemFromResponse(new Response('', { status: 503, statusText: 'Service Unavailable' }))).message).toBe('Service Unavailable');
  });

  it('turns every failing request of the client into an ApiError with the detail', async () => {
    const calls: { url: string; init?: RequestInit }[] = [];
    const api = new ApiClient('http://h/', async (url, init) => {
      calls.push({ url, init });
      return problem(400, { title: 'Bad options', detail: 'points: must be at least 100' });
    });
    await expect(api.createJob(new Blob(['v 0 0 0']), 'a.obj', { points: 5, seed: 1 })).rejects.toThrow('points: must be at least 100');
    await expect(api.getJob('abc')).rejects.toMatchObject({ status: 400 });
    expect(calls[0].url).toBe('http://h/v1/jobs');
    expect(calls[0].init?.method).toBe('POST');
    const form = calls[0].init?.body as FormData;
    expect(form.get('options')).toBe('{"points":5,"seed":1}');
    expect((form.get('mesh') as File).name).toBe('a.obj');
    expect(calls[1].url).toBe('http://h/v1/jobs/abc');
  });

  it('reports an unreachable server as a network error', async () => {
    const api = new ApiClient('', async () => {
      throw new TypeError('connection refused');
    });
    await expect(api.listJobs()).rejects.toMatchObject({ status: 0, title: 'Network error' });
  });

  it('rejects a success answer that is not JSON', async () => {
    const api = new ApiClient('', async () => new Response('<html>', { status: 200 }));
    await expect(api.getJob('x')).rejects.toMatchObject({ title: 'Bad response' });
  });

  it('shows a failed job by its problem detail', () => {
    expect(jobErrorMessage({ id: 'a', status: 'failed', error: { title: 'Invalid mesh', detail: 'no faces' } })).toBe('no faces');
    expect(jobErrorMessage({ id: 'a', status: 'failed', error: { title: 'Invalid mesh' } })).toBe('Invalid mesh');
    expect(jobErrorMessage({ id: 'a', status: 'canceled' })).toMatch(/canceled/);
  });
});

describe('job list and events', () => {
  it('normalises list pages', () => {
    expect(normalizeJobPage({ jobs: [{ id: 'a', status: 'queued' }], next: 'a' })).toEqual({ jobs: [{ id: 'a', status: 'queued' }], next: 'a' });
    expect(normalizeJobPage([{ id: 'b', status: 'failed' }]).next).toBeNull();
    expect(normalizeJobPage({ items: [], next_after: '' })).toEqual({ jobs: [], next: null });
    expect(() => normalizeJobPage('x')).toThrow(ApiError);
  });

  it('parses event payloads of this job only and merges progress', () => {
    expect(parseEventData('not json', 'a')).toBeNull();
    expect(parseEventData('{"id":"b","status":"running"}', 'a')).toBeNull();
    const p = parseEventData('{"status":"running","progress":{"stage":"relaxation","fraction":0.5}}', 'a')!;
    const j = mergeJob({ id: 'a', status: 'queued', progress: { stage: 'queued', fraction: 0 } }, p, 'a');
    expect(j).toMatchObject({ id: 'a', status: 'running', progress: { stage: 'relaxation', fraction: 0.5 } });
    expect(parseEventData('{"job":{"id":"a","status":"succeeded"}}', 'a')).toEqual({ id: 'a', status: 'succeeded' });
  });

  it('maps stage progress onto one bar that grows across stages', () => {
    const at = (stage: string, fraction: number) => overallProgress({ id: 'a', status: 'running', progress: { stage, fraction } });
    expect(at('load', 1)).toBeLessThanOrEqual(at('subdivide', 0));
    expect(at('relaxation', 0.2)).toBeLessThan(at('relaxation', 0.8));
    expect(at('relaxation', 1)).toBeLessThanOrEqual(at('output', 0));
    expect(at('mystery', 0.3)).toBeCloseTo(0.3);
    expect(overallProgress({ id: 'a', status: 'succeeded' })).toBe(1);
    expect(overallProgress({ id: 'a', status: 'queued' })).toBe(0);
  });
});
