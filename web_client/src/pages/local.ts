// Local viewer (#/local): opens the output folder of `stipple build` from disk (hierarchy.drc and
// optionally mesh.drc) without a server — same decoding and drawing as a job's viewer.
import { h } from './dom';
import { viewerPage } from './viewer';

export function localPage(root: HTMLElement, query: URLSearchParams): () => void {
  let dispose: (() => void) | null = null;
  const input = h('input', { type: 'file', id: 'drc-files', accept: '.drc', multiple: true });
  const error = h('p', { class: 'error', role: 'alert', hidden: true });
  root.replaceChildren(
    h('section', { class: 'upload' },
      h('h1', { text: 'Open a build folder' }),
      h('p', { class: 'status', text: 'Choose hierarchy.drc and mesh.drc from the output folder of `stipple build`.' }),
      h('label', { class: 'field', for: 'drc-files' }, h('span', { text: 'Draco files' }), input),
      error),
  );
  const open = async () => {
    const files = [...(input.files ?? [])];
    const hier = files.find((f) => /hierarchy/i.test(f.name)) ?? (files.length === 1 ? files[0] : undefined);
    const mesh = files.find((f) => f !== hier && /mesh/i.test(f.name));
    if (!hier) {
      error.textContent = 'Choose hierarchy.drc (and mesh.drc)';
      error.hidden = false;
      return;
    }
    try {
      const [hb, mb] = await Promise.all([hier.arrayBuffer(), mesh ? mesh.arrayBuffer() : Promise.resolve(null)]);
      dispose = viewerPage(root, null, 'local', query, { name: hier.name, hierarchy: hb, mesh: mb });
    } catch (e) {
      // A file that cannot be read (removed, no permission) must say so, not fail silently.
      error.textContent = `${hier.name}: ${e instanceof Error ? e.message : String(e)}`;
      error.hidden = false;
    }
  };
  input.addEventListener('change', () => void open());
  return () => dispose?.();
}
