// Web Worker: decodes hierarchy.drc / mesh.drc off the main thread with three's browser build of
// the Draco decoder (WASM), and transfers the typed arrays back without copying.
import wrapperSource from 'three/examples/jsm/libs/draco/draco_wasm_wrapper.js?raw';
import wasmUrl from 'three/examples/jsm/libs/draco/draco_decoder.wasm?url';
import { decodeHierarchy, decodeMesh, type DracoModule } from './decode';
import { decodeTile, tileTransferables } from '../tiles/decode_tile';
import { decodeGltfPrimitive, type DracoAttributeRequest } from './gltf_primitive';

export type DecodeRequest = {
  id: number;
  kind: 'hierarchy' | 'mesh' | 'tile' | 'gltf' | 'warm';
  bytes: ArrayBuffer;
  what: string;
  requests?: Record<string, DracoAttributeRequest>; // kind 'gltf': the primitive's attributes
};
export type DecodeReply = { id: number; ok: true; result: unknown } | { id: number; ok: false; error: string };

let modulePromise: Promise<DracoModule> | null = null;

function loadModule(): Promise<DracoModule> {
  if (!modulePromise) {
    modulePromise = (async () => {
      const wasmBinary = await (await fetch(wasmUrl)).arrayBuffer();
      // The wrapper is a classic script defining `DracoDecoderModule`; evaluate it as such.
      const factory = new Function(`${wrapperSource}\n;return DracoDecoderModule;`)();
      return new Promise<DracoModule>((resolve) => {
        factory({ wasmBinary, onModuleLoaded: (m: DracoModule) => resolve(m) });
      });
    })();
  }
  return modulePromise;
}

self.onmessage = async (ev: MessageEvent<DecodeRequest>) => {
  const { id, kind, bytes, what, requests } = ev.data;
  try {
    const M = await loadModule();
    const data = new Uint8Array(bytes);
    if (kind === 'warm') {
      (self as unknown as Worker).postMessage({ id, ok: true, result: null } satisfies DecodeReply);
    } else if (kind === 'hierarchy') {
      const h = decodeHierarchy(M, data, what);
      const transfer: ArrayBuffer[] = [h.position, h.normal, h.radius, h.level, h.face, h.uv].map((a) => a.buffer as ArrayBuffer);
      for (const a of [h.albedo, h.colour]) if (a) transfer.push(a.buffer as ArrayBuffer);
      (self as unknown as Worker).postMessage({ id, ok: true, result: h } satisfies DecodeReply, transfer);
    } else if (kind === 'gltf') {
      const p = decodeGltfPrimitive(M, data, requests ?? {}, what);
      const transfer = [p.index.buffer as ArrayBuffer, ...Object.values(p.attributes).map((a) => a.buffer as ArrayBuffer)];
      (self as unknown as Worker).postMessage({ id, ok: true, result: p } satisfies DecodeReply, transfer);
    } else if (kind === 'tile') {
      const t = decodeTile(M, data, what);
      (self as unknown as Worker).postMessage({ id, ok: true, result: t } satisfies DecodeReply, tileTransferables(t));
    } else {
      const m = decodeMesh(M, data, what);
      (self as unknown as Worker).postMessage({ id, ok: true, result: m } satisfies DecodeReply, [m.position.buffer, m.index.buffer]);
    }
  } catch (e) {
    (self as unknown as Worker).postMessage({ id, ok: false, error: (e as Error).message } satisfies DecodeReply);
  }
};
