// Start-up work done before a job is opened (issue 13: first stipples at once): the Draco
// worker with its WASM module, and a WebGL2 context with the stipple and mesh programs compiled,
// made when the app loads (or when a viewer page opens) and handed to the next viewer page.
import { warmDecoder } from '../draco/client';
import { defaultViewerSettings, type ViewerSettings } from '../options';
import { StippleRenderer } from './renderer';

let spare: StippleRenderer | null = null;

// Creates the spare renderer and starts the decoder, once; errors are left to the viewer page
// (it makes its own renderer and reports what fails).
export function warmViewer(): void {
  warmDecoder();
  if (spare) return;
  try {
    spare = new StippleRenderer(document.createElement('canvas'));
    spare.warmUp(defaultViewerSettings);
    performance.mark('stipple:gl-warm');
  } catch {
    spare = null;
  }
}

// The spare renderer put in place of `canvas` (its class, tab index and label carried over), or a
// new warmed-up renderer on `canvas`; throws as StippleRenderer does.
export function adoptRenderer(canvas: HTMLCanvasElement, settings: ViewerSettings): StippleRenderer {
  const r = spare;
  spare = null;
  if (!r || r.gl.isContextLost()) {
    const fresh = new StippleRenderer(canvas);
    fresh.warmUp(settings); // while the first tiles travel
    return fresh;
  }
  for (const a of Array.from(canvas.attributes)) r.canvas.setAttribute(a.name, a.value);
  canvas.replaceWith(r.canvas);
  return r;
}
