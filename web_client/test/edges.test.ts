import { describe, expect, it } from 'vitest';
import { sharpEdges } from '../src/viewer/edges';

// Unit cube, 8 shared vertices, 12 triangles (each face split along a diagonal).
const cubePos = Float32Array.from([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1]);
const quads = [
  [0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [0, 4, 7, 3],
];
const cubeIdx = Uint32Array.from(quads.flatMap(([a, b, c, d]) => [a, b, c, a, c, d]));

describe('sharp edges', () => {
  it('finds the 12 cube edges and not the face diagonals', () => {
    expect(sharpEdges(cubePos, cubeIdx, 40).length / 2).toBe(12);
  });

  it('finds none above 90 degrees on a closed cube', () => {
    expect(sharpEdges(cubePos, cubeIdx, 100).length).toBe(0);
  });

  it('welds split vertices so a per-face (STL-like) cube gives the same edges', () => {
    const pos: number[] = [];
    const idx: number[] = [];
    for (let i = 0; i < cubeIdx.length; ++i) {
      const v = cubeIdx[i];
      pos.push(cubePos[3 * v], cubePos[3 * v + 1], cubePos[3 * v + 2]);
      idx.push(i);
    }
    expect(sharpEdges(Float32Array.from(pos), Uint32Array.from(idx), 40).length / 2).toBe(12);
  });

  it('keeps boundary edges of an open surface', () => {
    const quad = Float32Array.from([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]);
    expect(sharpEdges(quad, Uint32Array.from([0, 1, 2, 0, 2, 3]), 40).length / 2).toBe(4);
  });
});
