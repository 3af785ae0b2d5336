// Promise interface to the decoding Web Worker (one worker, created on first use).
import type { DecodedHierarchy, DecodedMesh } from './decode';
import type { DecodedTile } from '../tiles/decode_tile';
import type { DecodeReply, DecodeRequest } from './worker';
import type { DecodedPrimitive, DracoAttributeRequest } from './gltf_primitive';

let worker: Worker | null = null;
let nextId = 1;
const pending = new Map<number, { resolve: (v: unknown) => void; reject: (e: Error) => void }>();

function getWorker(): Worker {
  if (!worker) {
    worker = new Worker(new URL('./worker.ts', import.meta.url), { type: 'module' });
    worker.onmessage = (ev: MessageEvent<DecodeReply>) => {
      const p = pending.get(ev.data.id);
      if (!p) return;
      pending.delete(ev.data.id);
      if (ev.data.ok) p.resolve(ev.data.result);
      else p.reject(new Error(ev.data.error));
    };
    worker.onerror = (ev) => {
      for (const p of pending.values()) p.reject(new Error(`decoder worker failed: ${ev.message}`));
      pending.clear();
    };
  }
  return worker;
}

function request<T>(kind: DecodeRequest['kind'], bytes: ArrayBuffer, what: string, requests?: Record<string, DracoAttributeRequest>): Promise<T> {
  const id = nextId++;
  return new Promise<T>((resolve, reject) => {
    pending.set(id, { resolve: resolve as (v: unknown) => void, reject });
    getWorker().postMessage({ id, kind, bytes, what, requests } satisfies DecodeRequest, [bytes]);
  });
}

export const decodeHierarchyInWorker = (bytes: ArrayBuffer, what = 'hierarchy.drc') =>
  request<DecodedHierarchy>('hierarchy', bytes, what);
export const decodeMeshInWorker = (bytes: ArrayBuffer, what = 'mesh.drc') => request<DecodedMesh>('mesh', bytes, what);
// Starts the worker and its WASM module now (page load), so the first decode does not wait for them.
let warmed = false;
export function warmDecoder(): void {
  if (warmed) return;
  warmed = true;
  request<null>('warm', new ArrayBuffer(0), 'warm-up').then(() => performance.mark('stipple:decoder-warm'), () => (warmed = false));
}
export const decodeTileInWorker = (bytes: ArrayBuffer, what: string) => request<DecodedTile>('tile', bytes, what);
// A glTF primitive's KHR_draco_mesh_compression payload (the bytes are copied: the caller keeps its
// file).
export const decodeGltfPrimitiveInWorker = (bytes: Uint8Array, requests: Record<string, DracoAttributeRequest>, what: string) =>
  request<DecodedPrimitive>('gltf', bytes.slice().buffer, what, requests);
