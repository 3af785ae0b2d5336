// scene.glb with KHR_draco_mesh_compression (scene format version 2): the reader takes the mesh
// from the Draco payload (npm draco3d here, three's build in the browser) and checks its counts
// against the accessors.
import { describe, expect, it } from 'vitest';
import { decodeGltfPrimitive } from '../src/draco/gltf_primitive';
import { decodeSceneGlbDraco, readSceneGlb, type DracoDecode } from '../src/scene/gltf';
import { decoderModule, encodeMesh, icosphere } from './draco_fixture';

/* eslint-disable @typescript-eslint/no-explicit-any */
// A GLB of one Draco-compressed mesh on one node: accessors without buffer views, the payload in
// the one buffer view.
async function dracoGlb(edit: (json: any) => void = () => {}): Promise<{ bytes: Uint8Array; position: Float32Array; index: Uint32Array }> {
  const { position, index } = icosphere(1);
  const payload = await encodeMesh(position, index);
  const padded = new Uint8Array(Math.ceil(payload.byteLength / 4) * 4);
  padded.set(payload);
  const json: any = {
    asset: { version: '2.0' },
    extensionsUsed: ['KHR_draco_mesh_compression'],
    extensionsRequired: ['KHR_draco_mesh_compression'],
    buffers: [{ byteLength: padded.byteLength }],
    bufferViews: [{ buffer: 0, byteOffset: 0, byteLength: payload.byteLength }],
    accessors: [
      { componentType: 5126, count: position.length / 3, type: 'VEC3' },
      { componentType: 5125, count: index.length, type: 'SCALAR' },
    ],
    meshes: [{ name: 'ball', primitives: [{ attributes: { POSITION: 0 }, indices: 1, extensions: { KHR_draco_mesh_compression: { bufferView: 0, attributes: { POSITION: 0 } } } }] }],
    nodes: [{ name: 'ball', mesh: 0 }],
    scenes: [{ nodes: [0] }],
  };
  edit(json);
  let text = JSON.stringify(json);
  while (text.length % 4) text += ' ';
  const j = new TextEncoder().encode(text);
  const out = new Uint8Array(28 + j.byteLength + padded.byteLength);
  const dv = new DataView(out.buffer);
  [0x46546c67, 2, out.byteLength, j.byteLength, 0x4e4f534a].forEach((v, i) => dv.setUint32(4 * i, v, true));
  out.set(j, 20);
  dv.setUint32(20 + j.byteLength, padded.byteLength, true);
  dv.setUint32(24 + j.byteLength, 0x004e4942, true);
  out.set(padded, 28 + j.byteLength);
  return { bytes: out, position, index };
}

const decode: DracoDecode = async (bytes, requests, what) => decodeGltfPrimitive(await decoderModule(), bytes, requests, what);

describe('scene.glb with Draco-compressed meshes', () => {
  it('reads the mesh from the payload in its own vertex and triangle order', async () => {
    const { bytes, position, index } = await dracoGlb();
    const s = readSceneGlb(bytes, await decodeSceneGlbDraco(bytes, decode));
    expect(s.meshes[0].name).toBe('ball');
    expect(Array.from(s.meshes[0].index)).toEqual(Array.from(index));
    expect(Array.from(s.meshes[0].position)).toEqual(Array.from(position));
  });

  it('refuses a payload whose counts disagree with the accessors, a wrong id, and no decoding', async () => {
    const lying = await dracoGlb((j) => (j.accessors[1].count -= 3));
    expect(() => readSceneGlb(lying.bytes, [undefined])).toThrow(/Draco-compressed, and not decoded/);
    const d = await decodeSceneGlbDraco(lying.bytes, decode);
    expect(() => readSceneGlb(lying.bytes, d)).toThrow(/counts \d+, the Draco data/);
    const wrongId = await dracoGlb((j) => (j.meshes[0].primitives[0].extensions.KHR_draco_mesh_compression.attributes.POSITION = 5));
    await expect(decodeSceneGlbDraco(wrongId.bytes, decode)).rejects.toThrow(/POSITION \(id 5\) is not in the Draco data/);
    const beyond = await dracoGlb((j) => (j.bufferViews[0].byteLength = 1 << 20));
    await expect(decodeSceneGlbDraco(beyond.bytes, decode)).rejects.toThrow(/lies beyond the buffer/);
  });
});
