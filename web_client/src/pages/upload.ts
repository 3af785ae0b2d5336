// Upload page: drag and drop or file picker, job options, a progress bar fed by the job's
// server-sent events, and the server's problem detail when anything fails.
import { ApiClient, ApiError, jobErrorMessage, overallProgress } from '../api';
import { MESH_EXTENSIONS, POINTS_DEFAULT, meshFormatOf, parseJobOptions } from '../options';
import { h } from './dom';

export function uploadPage(root: HTMLElement, api: ApiClient): () => void {
  let file: File | null = null;
  let stop: (() => void) | null = null;
  const accept = MESH_EXTENSIONS.map((e) => `.${e}`).join(',');
  const input = h('input', { type: 'file', id: 'mesh-file', name: 'mesh', accept, class: 'sr-only' });
  const chosen = h('span', { class: 'chosen', text: 'No file chosen' });
  const drop = h(
    'label',
    { class: 'drop', for: 'mesh-file', tabindex: 0 },
    h('strong', { text: 'Drop a mesh here' }),
    h('span', { text: ' or click to choose one (OBJ, PLY, STL, OFF, or a glTF / GLB scene)' }),
    h('br'),
    chosen,
  );
  const points = h('input', { type: 'text', inputmode: 'numeric', id: 'points', name: 'points', value: String(POINTS_DEFAULT), 'aria-describedby': 'points-hint' });
  const seed = h('input', { type: 'text', inputmode: 'numeric', id: 'seed', name: 'seed', value: '1' });
  const submit = h('button', { type: 'submit', class: 'primary', text: 'Build stipples' });
  const bar = h('progress', { max: 1, value: 0, class: 'bar', id: 'job-progress', 'aria-label': 'Job progress', hidden: true });
  const state = h('p', { class: 'status', role: 'status', 'aria-live': 'polite' });
  const error = h('p', { class: 'error', role: 'alert', hidden: true });
  const form = h(
    'form',
    { class: 'upload', novalidate: true },
    h('h1', { text: 'New stipple job' }),
    drop,
    input,
    h('div', { class: 'row' },
      h('label', { class: 'field', for: 'points' }, h('span', { text: 'Target points' }), points, h('small', { id: 'points-hint', text: '100 to 20,000,000' })),
      h('label', { class: 'field', for: 'seed' }, h('span', { text: 'Seed' }), seed)),
    submit,
    bar,
    state,
    error,
  );
  root.replaceChildren(form);

  const showError = (msg: string) => {
    error.textContent = msg;
    error.hidden = false;
  };
  const choose = (f: File | null) => {
    file = f;
    error.hidden = true;
    chosen.textContent = f ? `${f.name} (${(f.size / 1024).toFixed(1)} KiB)` : 'No file chosen';
    if (f) {
      const fmt = meshFormatOf(f.name);
      if (!fmt.ok) showError(fmt.error);
    }
  };
  input.addEventListener('change', () => choose(input.files?.[0] ?? null));
  drop.addEventListener('keydown', (e) => {
    if (e.key === 'Enter' || e.key === ' ') {
      e.preventDefault();
      input.click();
    }
  });
  for (const ev of ['dragenter', 'dragover'])
    drop.addEventListener(ev, (e) => {
      e.preventDefault();
      drop.classList.add('over');
    });
  for (const ev of ['dragleave', 'drop']) drop.addEventListener(ev, () => drop.classList.remove('over'));
  drop.addEventListener('drop', (e) => {
    e.preventDefault();
    choose(e.dataTransfer?.files?.[0] ?? null);
  });

  const send = async () => {
    error.hidden = true;
    if (!file) return showError('Choose a mesh file first');
    const fmt = meshFormatOf(file.name);
    if (!fmt.ok) return showError(fmt.error);
    const opts = parseJobOptions({ points: points.value, seed: seed.value });
    if (!opts.ok) return showError(opts.error);
    submit.disabled = true;
    bar.hidden = false;
    bar.value = 0;
    state.textContent = `Uploading ${file.name}…`;
    try {
      const job = await api.createJob(file, file.name, opts.value);
      state.textContent = `Job ${job.id} ${job.status}`;
      stop?.();
      stop = api.watchJob(
        job.id,
        (j) => {
          bar.value = Math.max(Number(bar.value), overallProgress(j));
          const stage = j.status === 'running' && j.progress?.stage ? ` — ${j.progress.stage.replace(/_/g, ' ')} ${Math.round((j.progress.fraction ?? 0) * 100)}%` : '';
          state.textContent = `Job ${j.id} ${j.status}${stage}`;
          if (j.status === 'succeeded') {
            bar.value = 1;
            location.hash = `#/jobs/${j.id}`;
          } else if (j.status === 'failed' || j.status === 'canceled') {
            submit.disabled = false;
            bar.hidden = true;
            showError(`${file?.name ?? 'mesh'}: ${jobErrorMessage(j)}`);
          }
        },
        (err) => {
          submit.disabled = false;
          showError(err.message);
        },
      );
    } catch (err) {
      submit.disabled = false;
      bar.hidden = true;
      state.textContent = '';
      const msg = err instanceof ApiError ? err.message : String(err);
      showError(`${file.name}: ${msg}`);
    }
  };
  form.addEventListener('submit', (e) => {
    e.preventDefault();
    void send();
  });
  return () => stop?.();
}
