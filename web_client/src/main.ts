// Entry: a hash router over the three pages (upload, jobs, viewer).
import './style.css';
import { ApiClient } from './api';
import { parseRoute } from './options';
import { jobsPage } from './pages/jobs';
import { uploadPage } from './pages/upload';
import { viewerPage } from './pages/viewer';
import { localPage } from './pages/local';
import { sceneViewerPage } from './pages/scene_viewer';
import { h } from './pages/dom';
import { warmViewer } from './viewer/warm';

const api = new ApiClient('');
const root = document.getElementById('app')!;
let dispose: (() => void) | null = null;

function route(): void {
  dispose?.();
  dispose = null;
  const r = parseRoute(location.hash);
  document.querySelectorAll('header nav a').forEach((a) => {
    const href = a.getAttribute('href');
    const current = (r.page === 'upload' && href === '#/') || (r.page !== 'upload' && href === '#/jobs');
    if (current) a.setAttribute('aria-current', 'page');
    else a.removeAttribute('aria-current');
  });
  // Issue 13: the Draco worker and a WebGL context get ready before a job is opened (a viewer
  // page started from the address makes its own at once).
  if (r.page !== 'viewer') setTimeout(warmViewer, 0);
  switch (r.page) {
    case 'upload':
      dispose = uploadPage(root, api);
      break;
    case 'jobs':
      dispose = jobsPage(root, api);
      break;
    case 'viewer':
      dispose = viewerPage(root, api, r.id, r.query, undefined, () => {
        // A scene job: the scene viewer takes over the page.
        dispose?.();
        dispose = sceneViewerPage(root, api, r.id, r.query);
      });
      break;
    case 'local':
      dispose = localPage(root, r.query);
      break;
    default:
      root.replaceChildren(h('h1', { text: 'Not found' }), h('p', {}, `Nothing at ${r.path}. `, h('a', { href: '#/', text: 'Upload a mesh' })));
  }
}

window.addEventListener('hashchange', route);
route();
