// WebGL2 host of the shared stipple shaders (proto/shaders, contract in its README.md): the mesh
// depth pass, the instanced stipple quads drawn chunk by chunk down to each chunk's visible prefix,
// and the sharp-edge lines. three.js only supplies the camera and its matrices.
import * as THREE from 'three';
import stippleVert from '@shaders/stipple.vert?raw';
import stippleFrag from '@shaders/stipple.frag?raw';
import meshVert from '@shaders/mesh.vert?raw';
import meshFrag from '@shaders/mesh.frag?raw';
import type { DecodedHierarchy, DecodedMesh } from '../draco/decode';
import { buildChunks, fadeFromLevelCounts, minRadiusPx, selectRanges, totalCount, type ChunkLayout, type DrawRange } from '../lod';
import type { ViewerSettings } from '../options';
import { sharpEdges } from './edges';
import { ColourLayer, colourInChunkOrder, defaultColourSettings, type ColourSettings } from './colour';
import { clearFrame, compile, createContext, finishGpu, floatAttrib, setCameraUniforms, uploadBuffer, type Program } from './gl';
import type { TileStreamer } from '../tiles/streamer';
import type { Vec3 } from '../tiles/tile_index';

const SILHOUETTE_THRESHOLD = 0.3;

export interface FrameStats {
  points: number; // instances submitted this frame (the visible prefixes)
  ranges: number; // chunk draw calls
  total: number; // points in the hierarchy
}

export function hexToRgb(hex: string): [number, number, number] {
  const v = parseInt(hex.replace('#', ''), 16);
  return [((v >> 16) & 255) / 255, ((v >> 8) & 255) / 255, (v & 255) / 255];
}

/**
 * The stipple program's per-frame uniforms that depend only on the camera, the viewport and the
 * settings: one place for every renderer of stipple.vert (the mesh viewer and the scene viewer).
 */
export function setStippleFrameUniforms(
  gl: WebGL2RenderingContext,
  p: Program,
  eye: THREE.Vector3,
  width: number,
  height: number,
  s: ViewerSettings,
  fade: number,
): void {
  const u = (name: string) => p.uniforms.get(name) ?? null;
  gl.uniform3f(u('u_camera_position'), eye.x, eye.y, eye.z);
  gl.uniform2f(u('u_viewport'), width, height);
  gl.uniform1f(u('u_gamma'), 1 / s.darkness);
  gl.uniform1f(u('u_saturation'), s.saturation);
  gl.uniform1f(u('u_max_size'), s.maxSize);
  gl.uniform1f(u('u_fade'), fade);
  gl.uniform1i(u('u_silhouettes'), s.silhouettes ? 1 : 0);
  gl.uniform1f(u('u_silhouette_threshold'), SILHOUETTE_THRESHOLD);
}

// Light direction (towards the light) from angles relative to the camera: azimuth turns it to the
// right of the view direction, elevation lifts it above the view's horizon. Camera-relative so the
// light stays where the user set it while orbiting (the tone follows the view, like a headlamp).
export function lightDirection(camera: THREE.Camera, azimuthDeg: number, elevationDeg: number): THREE.Vector3 {
  const az = (azimuthDeg * Math.PI) / 180;
  const el = (elevationDeg * Math.PI) / 180;
  const eye = new THREE.Vector3(Math.cos(el) * Math.sin(az), Math.sin(el), Math.cos(el) * Math.cos(az));
  return eye.applyQuaternion(camera.quaternion).normalize();
}

// A frame's start in both renderers: the camera's matrices brought up to date, the viewport
// cleared to the paper colour (viewer/gl.ts clearFrame); returns the light and the paper colour.
export function beginStippleFrame(
  gl: WebGL2RenderingContext,
  camera: THREE.PerspectiveCamera,
  width: number,
  height: number,
  s: ViewerSettings,
): { light: THREE.Vector3; paper: [number, number, number] } {
  camera.updateMatrixWorld();
  camera.updateProjectionMatrix();
  const light = lightDirection(camera, s.lightAzimuth, s.lightElevation);
  const paper = hexToRgb(s.paperColor);
  clearFrame(gl, width, height, paper);
  return { light, paper };
}

// The view frustum widened by `marginPx` pixels on every side (the half size of the largest
// stipple quad: a point centre that far outside the picture still inks its border pixels).
export function widenedFrustum(camera: THREE.PerspectiveCamera, width: number, height: number, marginPx: number): THREE.Frustum {
  const p = camera.projectionMatrix.clone();
  p.elements[0] *= width / (width + 2 * marginPx);
  p.elements[5] *= height / (height + 2 * marginPx);
  return new THREE.Frustum().setFromProjectionMatrix(new THREE.Matrix4().multiplyMatrices(p, camera.matrixWorldInverse));
}

export class StippleRenderer {
  readonly gl: WebGL2RenderingContext;
  private stipple: Program;
  private mesh: Program;
  private stippleVao: WebGLVertexArrayObject;
  private meshVao: WebGLVertexArrayObject;
  private buffers: WebGLBuffer[] = [];
  private pointBuffers: { position: WebGLBuffer; normal: WebGLBuffer; radius: WebGLBuffer } | null = null;
  private layout: ChunkLayout | null = null;
  private radii: Float32Array = new Float32Array(0);
  private fade = 4;
  private meshTriangles = 0;
  private edgeBuffer: WebGLBuffer | null = null;
  private edgeCount = 0;
  private edgeAngle = -1;
  private meshData: DecodedMesh | null = null;
  private meshIndexBuffer: WebGLBuffer | null = null;
  private lastRanges: DrawRange[] = [];
  // false: draw every point of every chunk (no prefix LOD, no culling) — for measurements only.
  lod = true;
  // Issue 13: the points come from streamed tiles (tiles/streamer.ts) instead of hierarchy.drc.
  private tiles: TileStreamer | null = null;

  constructor(readonly canvas: HTMLCanvasElement) {
    const gl = createContext(canvas);
    this.gl = gl;
    this.stipple = compile(gl, stippleVert, stippleFrag, 'stipple program');
    this.mesh = compile(gl, meshVert, meshFrag, 'mesh program');
    this.stippleVao = gl.createVertexArray()!;
    this.meshVao = gl.createVertexArray()!;
    // The quad corners, shared by every instance.
    gl.bindVertexArray(this.stippleVao);
    floatAttrib(gl, this.stipple, 'a_corner', this.buffer(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 1, -1, -1, 1, 1, 1])), 2, 0, 0);
    gl.bindVertexArray(null);
  }

  private buffer(target: number, data: ArrayBufferView): WebGLBuffer {
    return uploadBuffer(this.gl, this.buffers, target, data);
  }

  // Colour drives the tone (issue 11): viewer/colour.ts.
  private colourLayer = new ColourLayer();
  colourSettings: ColourSettings = { ...defaultColourSettings };
  get hasColour(): boolean {
    return this.colourLayer.hasColour;
  }

  get pointCount(): number {
    return this.tiles ? this.tiles.index.pointCount : this.radii.length;
  }

  // Draws the streamed tiles of `s` (uploads its root now); replaces setHierarchy.
  setTiles(s: TileStreamer): void {
    s.attach(this.gl);
    this.tiles = s;
    this.fade = fadeFromLevelCounts(s.index.levelCounts);
  }

  // Uploads the hierarchy regrouped into spatial chunks (hierarchy order kept inside each).
  setHierarchy(h: DecodedHierarchy): void {
    const gl = this.gl;
    const layout = buildChunks(h.position, 4);
    const n = h.count;
    const pos = new Float32Array(3 * n);
    const nrm = new Float32Array(3 * n);
    const rad = new Float32Array(n);
    for (let j = 0; j < n; ++j) {
      const i = layout.order[j];
      pos[3 * j] = h.position[3 * i];
      pos[3 * j + 1] = h.position[3 * i + 1];
      pos[3 * j + 2] = h.position[3 * i + 2];
      nrm[3 * j] = h.normal[3 * i];
      nrm[3 * j + 1] = h.normal[3 * i + 1];
      nrm[3 * j + 2] = h.normal[3 * i + 2];
      rad[j] = h.radius[i];
    }
    this.layout = layout;
    this.radii = rad;
    this.fade = fadeFromLevelCounts(h.levelCounts);
    this.colourLayer.upload(gl, colourInChunkOrder(h.albedo, h.colour, layout.order));
    this.pointBuffers = {
      position: this.buffer(gl.ARRAY_BUFFER, pos),
      normal: this.buffer(gl.ARRAY_BUFFER, nrm),
      radius: this.buffer(gl.ARRAY_BUFFER, rad),
    };
  }

  setMesh(m: DecodedMesh): void {
    const gl = this.gl;
    this.meshData = m;
    gl.bindVertexArray(this.meshVao);
    const vb = this.buffer(gl.ARRAY_BUFFER, m.position);
    const loc = this.mesh.attribs.get('a_position');
    if (loc !== undefined && loc >= 0) {
      gl.enableVertexAttribArray(loc);
      gl.vertexAttribPointer(loc, 3, gl.FLOAT, false, 0, 0);
    }
    const nloc = this.mesh.attribs.get('a_normal');
    if (nloc !== undefined && nloc >= 0) {
      gl.disableVertexAttribArray(nloc);
      gl.vertexAttrib3f(nloc, 0, 0, 1);
    }
    void vb;
    this.meshIndexBuffer = this.buffer(gl.ELEMENT_ARRAY_BUFFER, m.index);
    this.meshTriangles = m.index.length / 3;
    gl.bindVertexArray(null);
  }

  private ensureEdges(angle: number): void {
    if (!this.meshData || angle === this.edgeAngle) return;
    const gl = this.gl;
    const pairs = sharpEdges(this.meshData.position, this.meshData.index, angle);
    if (this.edgeBuffer) gl.deleteBuffer(this.edgeBuffer);
    this.edgeBuffer = gl.createBuffer()!;
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.edgeBuffer);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, pairs, gl.STATIC_DRAW);
    this.edgeCount = pairs.length;
    this.edgeAngle = angle;
  }

  // Draws one frame; returns what was submitted.
  render(camera: THREE.PerspectiveCamera, s: ViewerSettings): FrameStats {
    const gl = this.gl;
    const w = this.canvas.width;
    const h = this.canvas.height;
    const { light, paper } = beginStippleFrame(gl, camera, w, h, s);
    const ink = hexToRgb(s.stippleColor);
    const opaque = s.layer === 'opaque';

    // 1. Depth pass in the paper colour, pushed back slightly (README "Depth pass").
    if (opaque && this.meshTriangles > 0) {
      gl.useProgram(this.mesh.program);
      setCameraUniforms(gl, this.mesh, camera, light);
      gl.uniform3fv(this.mesh.uniforms.get('u_color') ?? null, paper);
      gl.uniform1i(this.mesh.uniforms.get('u_shaded') ?? null, 0);
      gl.enable(gl.POLYGON_OFFSET_FILL);
      gl.polygonOffset(s.maxSize / 3, 1); // proto/shaders/README.md: the push grows with D
      gl.bindVertexArray(this.meshVao);
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.meshIndexBuffer);
      gl.drawElements(gl.TRIANGLES, this.meshTriangles * 3, gl.UNSIGNED_INT, 0);
      gl.disable(gl.POLYGON_OFFSET_FILL);
    }

    // 2. Stipples: each visible chunk down to its own prefix.
    let ranges: DrawRange[] = [];
    let tilePoints = 0;
    let tileCalls = 0;
    if ((this.layout && this.pointBuffers) || this.tiles) {
      const p = this.stipple;
      const u = (name: string) => p.uniforms.get(name) ?? null;
      gl.useProgram(p.program);
      setCameraUniforms(gl, p, camera, light);
      const eye = camera.getWorldPosition(new THREE.Vector3());
      setStippleFrameUniforms(gl, p, eye, w, h, s, this.fade);
      gl.uniform1i(u('u_cull_back'), opaque ? 1 : 0);
      gl.uniform3fv(u('u_stipple_color'), ink);
      this.colourLayer.setUniforms(gl, p.uniforms, this.colourSettings);

      const frustum = new THREE.Frustum().setFromProjectionMatrix(
        new THREE.Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse),
      );
      const sphere = new THREE.Sphere();
      const focalPx = camera.projectionMatrix.elements[5] * 0.5 * h;
      const rMin = minRadiusPx(s.maxSize, this.fade, s.saturation, s.silhouettes);
      ranges = !this.layout ? [] : !this.lod
        ? this.layout.chunks.map((c) => ({ start: c.start, count: c.count }))
        : selectRanges(
        this.layout,
        this.radii,
        {
          eye: [eye.x, eye.y, eye.z],
          focalPx,
          near: camera.near,
          sphereVisible: (c, r) => frustum.intersectsSphere(sphere.set(new THREE.Vector3(c[0], c[1], c[2]), r)),
        },
        rMin,
      );

      gl.depthMask(false);
      gl.enable(gl.BLEND);
      gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
      gl.bindVertexArray(this.stippleVao);
      const attr = (name: string, buf: WebGLBuffer, comps: number, offsetBytes: number) => floatAttrib(gl, p, name, buf, comps, 1, offsetBytes);
      const b = this.pointBuffers;
      for (const r of b ? ranges : []) {
        // No baseInstance in WebGL2: re-point the instance attributes at the chunk.
        attr('a_position', b!.position, 3, r.start * 12);
        attr('a_normal', b!.normal, 3, r.start * 12);
        attr('a_radius', b!.radius, 1, r.start * 4);
        this.colourLayer.bind(gl, p.attribs, r.start);
        gl.drawArraysInstanced(gl.TRIANGLE_STRIP, 0, 4, r.count);
      }
      if (this.tiles) {
        const box = new THREE.Box3();
        const [lo, hi] = [new THREE.Vector3(), new THREE.Vector3()];
        const vp = new THREE.Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse);
        const wide = widenedFrustum(camera, w, h, s.maxSize / 2 + 1);
        const view = { eye: [eye.x, eye.y, eye.z] as Vec3, focalPx, near: camera.near, rMinPx: rMin, viewProjection: vp.elements,
          boxVisible: (a: Vec3, b: Vec3) => frustum.intersectsBox(box.set(lo.set(...a), hi.set(...b))),
          chunkVisible: (a: Vec3, b: Vec3) => wide.intersectsBox(box.set(lo.set(...a), hi.set(...b))), cullBack: opaque };
        [tilePoints, tileCalls] = this.tiles.draw(gl, p, view, this.colourSettings);
      }
      gl.disable(gl.BLEND);
    }

    // 3. Sharp edges on top, 1-pixel lines in the ink colour, depth-tested against the depth pass.
    if (s.edges && this.meshData) {
      this.ensureEdges(s.edgeAngle);
      if (this.edgeCount > 0) {
        gl.useProgram(this.mesh.program);
        setCameraUniforms(gl, this.mesh, camera, light);
        gl.uniform3fv(this.mesh.uniforms.get('u_color') ?? null, ink);
        gl.uniform1i(this.mesh.uniforms.get('u_shaded') ?? null, 0);
        gl.depthMask(false);
        gl.bindVertexArray(this.meshVao);
        gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.edgeBuffer);
        gl.drawElements(gl.LINES, this.edgeCount, gl.UNSIGNED_INT, 0);
        // Leave the VAO's element buffer pointing at the triangles for the next depth pass.
        gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.meshIndexBuffer);
      }
    }
    gl.bindVertexArray(null);
    gl.depthMask(true);
    this.lastRanges = ranges;
    return { points: totalCount(ranges) + tilePoints, ranges: ranges.length + tileCalls, total: this.pointCount };
  }

  // Ink coverage of a rectangle of the framebuffer (pixels, origin top-left): the mean of
  // (paper − pixel) / (paper − ink) in luminance, clamped to [0, 1].
  coverage(x: number, y: number, width: number, height: number, s: ViewerSettings): number {
    const gl = this.gl;
    const H = this.canvas.height;
    const px = new Uint8Array(width * height * 4);
    gl.readPixels(x, H - y - height, width, height, gl.RGBA, gl.UNSIGNED_BYTE, px);
    const lum = (r: number, g: number, b: number) => 0.2126 * r + 0.7152 * g + 0.0722 * b;
    const paper = hexToRgb(s.paperColor).map((c) => c * 255) as [number, number, number];
    const ink = hexToRgb(s.stippleColor).map((c) => c * 255) as [number, number, number];
    const lp = lum(...paper);
    const li = lum(...ink);
    const span = Math.abs(lp - li) > 1 ? lp - li : 1;
    let sum = 0;
    for (let i = 0; i < px.length; i += 4) sum += Math.min(1, Math.max(0, (lp - lum(px[i], px[i + 1], px[i + 2])) / span));
    return sum / (width * height);
  }

  // One frame of a 1-point hierarchy over a 1-triangle mesh, finished, then forgotten: the GL
  // driver compiles and links what the first real frame needs now (SwiftShader builds its
  // routines at the first draw), so a spare renderer (viewer/warm.ts) draws its first stipples
  // at once. Only on a renderer that has nothing set yet.
  warmUp(settings: ViewerSettings): void {
    this.canvas.width = 64;
    this.canvas.height = 64;
    this.setMesh({ position: new Float32Array([-1, -1, -0.5, 1, -1, -0.5, 0, 1, -0.5]), index: new Uint32Array([0, 1, 2]) });
    const one = { count: 1, position: new Float32Array(3), normal: new Float32Array([0, 0, 1]), radius: new Float32Array([1]), level: new Int32Array(1), face: new Int32Array(1), uv: new Float32Array(2) };
    this.setHierarchy({ ...one, metadata: {}, levelCounts: [1], bboxMin: [0, 0, 0], bboxMax: [0, 0, 0], sorted: true });
    const cam = new THREE.PerspectiveCamera(35, 1, 0.1, 10);
    cam.position.set(0, 0, 3);
    cam.lookAt(0, 0, 0);
    this.render(cam, { ...settings, edges: false });
    this.finish();
    clearFrame(this.gl, 64, 64, hexToRgb(settings.paperColor)); // what shows until the first frame
    this.layout = null;
    this.pointBuffers = null;
    this.radii = new Float32Array(0);
    this.meshData = null;
    this.meshTriangles = 0;
    this.meshIndexBuffer = null;
  }

  // Forces the GPU to finish (a 1-pixel read), for frame-time measurements.
  finish(): void {
    finishGpu(this.gl);
  }

  get ranges(): readonly DrawRange[] {
    return this.lastRanges;
  }

  dispose(): void {
    const gl = this.gl;
    for (const b of this.buffers) gl.deleteBuffer(b);
    this.tiles?.dispose();
    if (this.edgeBuffer) gl.deleteBuffer(this.edgeBuffer);
    gl.deleteVertexArray(this.stippleVao);
    gl.deleteVertexArray(this.meshVao);
    gl.deleteProgram(this.stipple.program);
    gl.deleteProgram(this.mesh.program);
    this.buffers = [];
  }
}
