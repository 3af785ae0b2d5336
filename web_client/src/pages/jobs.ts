// Jobs page: newest first, with status, thumbnail, open and delete; paginated with `after`.
import { ApiClient, ApiError, jobErrorMessage, type Job } from '../api';
import { formatTime, h } from './dom';

export function jobsPage(root: HTMLElement, api: ApiClient): () => void {
  const list = h('ul', { class: 'jobs', 'aria-label': 'Jobs, newest first' });
  const more = h('button', { type: 'button', text: 'Load more', hidden: true });
  const error = h('p', { class: 'error', role: 'alert', hidden: true });
  const empty = h('p', { class: 'status', hidden: true, text: 'No jobs yet. Upload a mesh to start one.' });
  root.replaceChildren(h('section', {}, h('h1', { text: 'Jobs' }), error, empty, list, more));
  let next: string | null = null;
  let alive = true;

  const item = (job: Job) => {
    const link = `#/jobs/${encodeURIComponent(job.id)}`;
    // The server lists a result file in `links` only when it exists.
    const thumbLink = job.links?.['thumbnail.png'];
    const thumb = thumbLink
      ? h('img', { src: api.url(thumbLink), alt: `Thumbnail of job ${job.id.slice(0, 12)}`, width: 96, height: 96, loading: 'lazy' })
      : h('div', { class: 'thumb-placeholder', 'aria-hidden': 'true' });
    thumb.addEventListener('error', () => thumb.classList.add('missing'));
    const del = h('button', { type: 'button', class: 'danger', text: job.status === 'queued' || job.status === 'running' ? 'Cancel' : 'Delete', 'aria-label': `Delete job ${job.id}` });
    const li = h(
      'li',
      { class: `job ${job.status}` },
      thumb,
      h(
        'div',
        { class: 'meta' },
        h('a', { href: link, class: 'open', text: `Job ${job.id.slice(0, 12)}` }),
        h('span', { class: `badge ${job.status}`, text: job.status }),
        h('small', { text: [formatTime(job.created), typeof job.result?.points === 'number' ? `${job.result.points.toLocaleString('en-US')} points` : ''].filter(Boolean).join(' · ') }),
        job.status === 'failed' ? h('small', { class: 'error', text: jobErrorMessage(job) }) : null,
      ),
      del,
    );
    const remove = async () => {
      del.disabled = true;
      try {
        await api.deleteJob(job.id);
        li.remove();
        if (list.children.length === 0) empty.hidden = false;
      } catch (e) {
        del.disabled = false;
        error.textContent = e instanceof ApiError ? e.message : String(e);
        error.hidden = false;
      }
    };
    del.addEventListener('click', () => void remove());
    return li;
  };

  const load = async () => {
    try {
      const page = await api.listJobs(30, next ?? undefined);
      if (!alive) return;
      for (const j of page.jobs) list.append(item(j));
      next = page.next;
      more.hidden = next === null;
      empty.hidden = list.children.length > 0;
    } catch (e) {
      error.textContent = e instanceof ApiError ? e.message : String(e);
      error.hidden = false;
    }
  };
  more.addEventListener('click', () => void load());
  void load();
  return () => {
    alive = false;
  };
}
