// WebGL2 renderer of scene results (proto/scene-format.md, "Rendering" and "Layers"): the CPU pose
// of scene.glb fills deform.vert's corner texture, the deformation pass moves every point onto its
// deformed face (transform feedback), and the captured position / normal / radius feed
// stipple.vert unchanged. Per-object styles:
//   stippled    – the object's polygons in the paper colour write depth (polygon offset as the
//                 single-mesh depth pass), its stipples are front-facing and depth-tested;
//   transparent – stipples only, back-facing ones too, depth-tested against the opaque objects;
//   shaded      – grey Lambert polygons (0.85 grey, the C++ render_shaded) writing depth;
//   hidden      – nothing.
import * as THREE from 'three';
import deformVert from '@shaders/deform.vert?raw';
import deformFrag from '@shaders/deform.frag?raw';
import stippleVert from '@shaders/stipple.vert?raw';
import stippleFrag from '@shaders/stipple.frag?raw';
import meshVert from '@shaders/mesh.vert?raw';
import meshFrag from '@shaders/mesh.frag?raw';
import type { DecodedHierarchy } from '../draco/decode';
import { fadeFromLevelCounts } from '../lod';
import type { ViewerSettings } from '../options';
import { compile, createContext, finishGpu, floatAttrib, setCameraUniforms, uploadBuffer, type Program } from '../viewer/gl';
import { beginStippleFrame, hexToRgb, setStippleFrameUniforms } from '../viewer/renderer';
import type { SceneGlb } from './gltf';
import { CORNER_COLUMNS, evaluatePose, fillCorners, twiceAreas, type Pose } from './pose';

export const OBJECT_STYLES = ['stippled', 'transparent', 'shaded', 'hidden'] as const;
export type ObjectStyle = (typeof OBJECT_STYLES)[number];
const SHADED_GREY: [number, number, number] = [0.85, 0.85, 0.85];

export interface SceneFrameStats {
  points: number; // points drawn (objects not hidden)
  total: number;
  deformMs: number; // CPU pose + upload + deformation pass of the last frame that moved
}

export class SceneRenderer {
  readonly gl: WebGL2RenderingContext;
  private deform: Program;
  private stipple: Program;
  private mesh: Program;
  private deformVao: WebGLVertexArrayObject;
  private stippleVao: WebGLVertexArrayObject;
  private meshVao: WebGLVertexArrayObject;
  private buffers: WebGLBuffer[] = [];
  private cornerTex: WebGLTexture;
  private corners: Float32Array;
  private normals: Float32Array;
  private cornerBuf: WebGLBuffer;
  private normalBuf: WebGLBuffer;
  private out: { position: WebGLBuffer; normal: WebGLBuffer; radius: WebGLBuffer };
  private tf: WebGLTransformFeedback;
  private restTwice: Float32Array;
  readonly faceBegin: number[] = [0];
  readonly pointBegin: number[] = [0];
  private fade: number;
  private posed: string | null = null;
  pose: Pose;
  deformMs = 0;

  constructor(
    readonly canvas: HTMLCanvasElement,
    readonly scene: SceneGlb,
    hierarchies: DecodedHierarchy[],
  ) {
    const gl = createContext(canvas);
    this.gl = gl;
    this.deform = compile(gl, deformVert, deformFrag, 'deformation program', ['v_position', 'v_normal', 'v_radius']);
    this.stipple = compile(gl, stippleVert, stippleFrag, 'stipple program');
    this.mesh = compile(gl, meshVert, meshFrag, 'mesh program');
    for (const m of scene.meshes) this.faceBegin.push(this.faceBegin[this.faceBegin.length - 1] + m.index.length / 3);
    for (const h of hierarchies) this.pointBegin.push(this.pointBegin[this.pointBegin.length - 1] + h.count);
    const faces = this.faceBegin[this.faceBegin.length - 1];
    const rows = Math.max(1, Math.ceil(faces / CORNER_COLUMNS));
    this.corners = new Float32Array(rows * CORNER_COLUMNS * 12);
    this.normals = new Float32Array(faces * 9);
    const rest = evaluatePose(scene, -1, 0);
    this.restTwice = twiceAreas(scene, rest);
    this.pose = rest;
    this.fade = fadeFromLevelCounts(sumLevels(hierarchies));

    this.cornerTex = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, this.cornerTex);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA32F, 3 * CORNER_COLUMNS, rows);
    this.cornerBuf = this.buffer(gl.ARRAY_BUFFER, this.corners, gl.DYNAMIC_DRAW);
    this.normalBuf = this.buffer(gl.ARRAY_BUFFER, this.normals, gl.DYNAMIC_DRAW);

    // Per point: global face, (u, v), rest radius, side sign (README "Deformation pass").
    const n = this.pointBegin[this.pointBegin.length - 1];
    const face = new Float32Array(n);
    const uv = new Float32Array(2 * n);
    const radius = new Float32Array(n);
    const side = new Float32Array(n);
    hierarchies.forEach((h, k) => this.pointAttributes(h, k, rest, face, uv, radius, side));
    this.deformVao = gl.createVertexArray();
    gl.bindVertexArray(this.deformVao);
    this.attr(this.deform, 'a_face', this.buffer(gl.ARRAY_BUFFER, face), 1, 0, 0);
    this.attr(this.deform, 'a_uv', this.buffer(gl.ARRAY_BUFFER, uv), 2, 0, 0);
    this.attr(this.deform, 'a_radius', this.buffer(gl.ARRAY_BUFFER, radius), 1, 0, 0);
    this.attr(this.deform, 'a_side', this.buffer(gl.ARRAY_BUFFER, side), 1, 0, 0);
    gl.bindVertexArray(null);
    this.out = {
      position: this.buffer(gl.ARRAY_BUFFER, new Float32Array(3 * n), gl.DYNAMIC_COPY),
      normal: this.buffer(gl.ARRAY_BUFFER, new Float32Array(3 * n), gl.DYNAMIC_COPY),
      radius: this.buffer(gl.ARRAY_BUFFER, new Float32Array(n), gl.DYNAMIC_COPY),
    };
    this.tf = gl.createTransformFeedback();

    this.stippleVao = gl.createVertexArray();
    gl.bindVertexArray(this.stippleVao);
    this.attr(this.stipple, 'a_corner', this.buffer(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 1, -1, -1, 1, 1, 1])), 2, 0, 0);
    for (const [name, v] of [['a_albedo', [1, 1, 1, 1]], ['a_colour', [1, 1, 1, 1]]] as const) {
      const loc = this.stipple.attribs.get(name);
      if (loc !== undefined && loc >= 0) {
        gl.disableVertexAttribArray(loc);
        gl.vertexAttrib4f(loc, v[0], v[1], v[2], v[3]);
      }
    }
    this.meshVao = gl.createVertexArray();
    gl.bindVertexArray(this.meshVao);
    this.attr(this.mesh, 'a_position', this.cornerBuf, 3, 0, 0, 16);
    this.attr(this.mesh, 'a_normal', this.normalBuf, 3, 0, 0);
    gl.bindVertexArray(null);
  }

  private buffer(target: number, data: ArrayBufferView, usage?: number): WebGLBuffer {
    return uploadBuffer(this.gl, this.buffers, target, data, usage);
  }

  private attr(p: Program, name: string, buf: WebGLBuffer, comps: number, divisor: number, offset: number, stride = 0): void {
    floatAttrib(this.gl, p, name, buf, comps, divisor, offset, stride);
  }

  // Object k's points: face made global, side +1 where the hierarchy's normal agrees with the rest
  // face's winding (so inward-wound meshes stay outward).
  private pointAttributes(h: DecodedHierarchy, k: number, rest: Pose, face: Float32Array, uv: Float32Array, radius: Float32Array, side: Float32Array): void {
    const m = this.scene.meshes[k];
    const p = rest.positions[k];
    const nf = m.index.length / 3;
    const b = this.pointBegin[k];
    for (let i = 0; i < h.count; ++i) {
      const f = h.face[i];
      if (f < 0 || f >= nf) throw new Error(`objects/${k}/hierarchy.drc: point ${i} is on face ${f} of ${nf}`);
      face[b + i] = this.faceBegin[k] + f;
      uv[2 * (b + i)] = h.uv[2 * i];
      uv[2 * (b + i) + 1] = h.uv[2 * i + 1];
      radius[b + i] = h.radius[i];
      const [a, bb, c] = [m.index[3 * f], m.index[3 * f + 1], m.index[3 * f + 2]];
      const ux = p[3 * bb] - p[3 * a], uy = p[3 * bb + 1] - p[3 * a + 1], uz = p[3 * bb + 2] - p[3 * a + 2];
      const vx = p[3 * c] - p[3 * a], vy = p[3 * c + 1] - p[3 * a + 1], vz = p[3 * c + 2] - p[3 * a + 2];
      const d = (uy * vz - uz * vy) * h.normal[3 * i] + (uz * vx - ux * vz) * h.normal[3 * i + 1] + (ux * vy - uy * vx) * h.normal[3 * i + 2];
      side[b + i] = d < 0 ? -1 : 1;
    }
  }

  get pointCount(): number {
    return this.pointBegin[this.pointBegin.length - 1];
  }

  // Poses the scene at (clip, time) and runs the deformation pass (skipped when nothing changed).
  setTime(clip: number, time: number): void {
    const key = `${clip}:${time}`;
    if (key === this.posed) return;
    this.posed = key;
    const t0 = performance.now();
    const gl = this.gl;
    this.pose = evaluatePose(this.scene, clip, time);
    fillCorners(this.scene, this.pose, this.restTwice, this.corners);
    this.smoothNormals();
    gl.bindTexture(gl.TEXTURE_2D, this.cornerTex);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, 3 * CORNER_COLUMNS, this.corners.length / (12 * CORNER_COLUMNS), gl.RGBA, gl.FLOAT, this.corners);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.cornerBuf);
    gl.bufferSubData(gl.ARRAY_BUFFER, 0, this.corners);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.normalBuf);
    gl.bufferSubData(gl.ARRAY_BUFFER, 0, this.normals);

    gl.useProgram(this.deform.program);
    gl.activeTexture(gl.TEXTURE0);
    gl.uniform1i(this.deform.uniforms.get('u_corners') ?? null, 0);
    gl.bindVertexArray(this.deformVao);
    gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, this.tf);
    gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, this.out.position);
    gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 1, this.out.normal);
    gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 2, this.out.radius);
    gl.enable(gl.RASTERIZER_DISCARD);
    gl.beginTransformFeedback(gl.POINTS);
    gl.drawArrays(gl.POINTS, 0, this.pointCount);
    gl.endTransformFeedback();
    gl.disable(gl.RASTERIZER_DISCARD);
    for (let i = 0; i < 3; ++i) gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, i, null);
    gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, null);
    gl.bindVertexArray(null);
    this.deformMs = performance.now() - t0;
  }

  // Smooth vertex normals of the deformed polygons (area-weighted face normals summed per vertex,
  // as the C++ shaded view), written per corner for the shaded style.
  private smoothNormals(): void {
    let f = 0;
    this.scene.meshes.forEach((m, k) => {
      const p = this.pose.positions[k];
      const vn = new Float64Array(p.length);
      for (let t = 0; t < m.index.length; t += 3) {
        const [a, b, c] = [3 * m.index[t], 3 * m.index[t + 1], 3 * m.index[t + 2]];
        const ux = p[b] - p[a], uy = p[b + 1] - p[a + 1], uz = p[b + 2] - p[a + 2];
        const vx = p[c] - p[a], vy = p[c + 1] - p[a + 1], vz = p[c + 2] - p[a + 2];
        const n = [uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx];
        for (const v of [a, b, c]) for (let e = 0; e < 3; ++e) vn[v + e] += n[e];
      }
      for (let t = 0; t < m.index.length; t += 3, ++f)
        for (let c = 0; c < 3; ++c) {
          const v = 3 * m.index[t + c];
          const l = Math.hypot(vn[v], vn[v + 1], vn[v + 2]) || 1;
          for (let e = 0; e < 3; ++e) this.normals[9 * f + 3 * c + e] = vn[v + e] / l;
        }
    });
  }

  // The deformed points as the GPU computed them (transform feedback read back).
  readDeformed(): { position: Float32Array; normal: Float32Array; radius: Float32Array } {
    const gl = this.gl;
    const n = this.pointCount;
    const read = (b: WebGLBuffer, len: number) => {
      const a = new Float32Array(len);
      gl.bindBuffer(gl.COPY_READ_BUFFER, b);
      gl.getBufferSubData(gl.COPY_READ_BUFFER, 0, a);
      gl.bindBuffer(gl.COPY_READ_BUFFER, null);
      return a;
    };
    return { position: read(this.out.position, 3 * n), normal: read(this.out.normal, 3 * n), radius: read(this.out.radius, n) };
  }

  render(camera: THREE.PerspectiveCamera, s: ViewerSettings, styles: ObjectStyle[]): SceneFrameStats {
    const gl = this.gl;
    const w = this.canvas.width;
    const h = this.canvas.height;
    const { light, paper } = beginStippleFrame(gl, camera, w, h, s);
    const objects = styles.map((st, k) => ({ st, k }));

    // 1. Opaque polygons: stippled ones in the paper colour, shaded ones grey, both writing depth.
    gl.useProgram(this.mesh.program);
    setCameraUniforms(gl, this.mesh, camera, light);
    gl.enable(gl.POLYGON_OFFSET_FILL);
    gl.polygonOffset(s.maxSize / 3, 1);
    gl.bindVertexArray(this.meshVao);
    for (const { st, k } of objects) {
      if (st !== 'stippled' && st !== 'shaded') continue;
      gl.uniform3fv(this.mesh.uniforms.get('u_color') ?? null, st === 'shaded' ? SHADED_GREY : paper);
      gl.uniform1i(this.mesh.uniforms.get('u_shaded') ?? null, st === 'shaded' ? 1 : 0);
      gl.drawArrays(gl.TRIANGLES, 3 * this.faceBegin[k], 3 * (this.faceBegin[k + 1] - this.faceBegin[k]));
    }
    gl.disable(gl.POLYGON_OFFSET_FILL);

    // 2. Stipples of stippled (front-facing) and transparent (both sides) objects, depth-tested.
    const p = this.stipple;
    const u = (name: string) => p.uniforms.get(name) ?? null;
    gl.useProgram(p.program);
    setCameraUniforms(gl, p, camera, light);
    setStippleFrameUniforms(gl, p, camera.getWorldPosition(new THREE.Vector3()), w, h, s, this.fade);
    gl.uniform3fv(u('u_stipple_color'), hexToRgb(s.stippleColor));
    gl.uniform1i(u('u_tone'), 0);
    gl.uniform1i(u('u_ink_from_colour'), 0);
    gl.depthMask(false);
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
    gl.bindVertexArray(this.stippleVao);
    let points = 0;
    for (const { st, k } of objects) {
      if (st !== 'stippled' && st !== 'transparent') continue;
      const b = this.pointBegin[k];
      const count = this.pointBegin[k + 1] - b;
      gl.uniform1i(u('u_cull_back'), st === 'stippled' ? 1 : 0);
      this.attr(p, 'a_position', this.out.position, 3, 1, 12 * b);
      this.attr(p, 'a_normal', this.out.normal, 3, 1, 12 * b);
      this.attr(p, 'a_radius', this.out.radius, 1, 1, 4 * b);
      gl.drawArraysInstanced(gl.TRIANGLE_STRIP, 0, 4, count);
      points += count;
    }
    gl.disable(gl.BLEND);
    gl.depthMask(true);
    gl.bindVertexArray(null);
    return { points, total: this.pointCount, deformMs: this.deformMs };
  }

  finish(): void {
    finishGpu(this.gl);
  }

  dispose(): void {
    const gl = this.gl;
    for (const b of this.buffers) gl.deleteBuffer(b);
    gl.deleteTexture(this.cornerTex);
    gl.deleteTransformFeedback(this.tf);
    for (const v of [this.deformVao, this.stippleVao, this.meshVao]) gl.deleteVertexArray(v);
    for (const p of [this.deform, this.stipple, this.mesh]) gl.deleteProgram(p.program);
    this.buffers = [];
  }
}

function sumLevels(hs: DecodedHierarchy[]): number[] {
  const out: number[] = [];
  for (const h of hs) h.levelCounts.forEach((c, l) => (out[l] = (out[l] ?? 0) + c));
  return Array.from(out, (c) => c ?? 0);
}
