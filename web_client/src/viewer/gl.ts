// WebGL2 plumbing shared by the mesh viewer's StippleRenderer (viewer/renderer.ts) and the scene
// viewer's SceneRenderer (scene/scene_renderer.ts): the context, program linking, buffers, float
// attributes, the per-program camera and light uniforms, the cleared frame and the GPU fence.
import type * as THREE from 'three';

const PREAMBLE = '#version 300 es\nprecision highp float;\nprecision highp int;\n';

export type Program = { program: WebGLProgram; uniforms: Map<string, WebGLUniformLocation>; attribs: Map<string, number> };

// The drawing context of both viewers (the buffer is kept for readPixels-based tests and exports).
export function createContext(canvas: HTMLCanvasElement): WebGL2RenderingContext {
  const gl = canvas.getContext('webgl2', { antialias: false, alpha: false, depth: true, preserveDrawingBuffer: true, premultipliedAlpha: false });
  if (!gl) throw new Error('This browser has no WebGL2: the viewer needs it');
  return gl;
}

// Compiles and links vs + fs with the WebGL2 preamble; `varyings`: outputs captured by transform
// feedback (one buffer each), bound before linking.
export function compile(gl: WebGL2RenderingContext, vs: string, fs: string, what: string, varyings: string[] = []): Program {
  const shader = (type: number, src: string) => {
    const s = gl.createShader(type)!;
    gl.shaderSource(s, PREAMBLE + src);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS))
      throw new Error(`${what}: shader compile failed: ${gl.getShaderInfoLog(s) ?? ''}`);
    return s;
  };
  const program = gl.createProgram();
  gl.attachShader(program, shader(gl.VERTEX_SHADER, vs));
  gl.attachShader(program, shader(gl.FRAGMENT_SHADER, fs));
  if (varyings.length > 0) gl.transformFeedbackVaryings(program, varyings, gl.SEPARATE_ATTRIBS);
  gl.linkProgram(program);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS))
    throw new Error(`${what}: link failed: ${gl.getProgramInfoLog(program) ?? ''}`);
  const uniforms = new Map<string, WebGLUniformLocation>();
  const nu = gl.getProgramParameter(program, gl.ACTIVE_UNIFORMS) as number;
  for (let i = 0; i < nu; ++i) {
    const info = gl.getActiveUniform(program, i)!;
    const loc = gl.getUniformLocation(program, info.name);
    if (loc) uniforms.set(info.name, loc);
  }
  const attribs = new Map<string, number>();
  const na = gl.getProgramParameter(program, gl.ACTIVE_ATTRIBUTES) as number;
  for (let i = 0; i < na; ++i) {
    const info = gl.getActiveAttrib(program, i)!;
    attribs.set(info.name, gl.getAttribLocation(program, info.name));
  }
  return { program, uniforms, attribs };
}

// A new buffer holding `data`, appended to `owned` (the renderer deletes them on dispose).
export function uploadBuffer(gl: WebGL2RenderingContext, owned: WebGLBuffer[], target: number, data: ArrayBufferView, usage?: number): WebGLBuffer {
  const b = gl.createBuffer();
  gl.bindBuffer(target, b);
  gl.bufferData(target, data as ArrayBufferView<ArrayBuffer>, usage ?? gl.STATIC_DRAW);
  owned.push(b);
  return b;
}

// Points p's float attribute `name` (absent from the program: nothing) at buf.
export function floatAttrib(gl: WebGL2RenderingContext, p: Program, name: string, buf: WebGLBuffer, comps: number, divisor: number, offset: number, stride = 0): void {
  const loc = p.attribs.get(name);
  if (loc === undefined || loc < 0) return;
  gl.bindBuffer(gl.ARRAY_BUFFER, buf);
  gl.enableVertexAttribArray(loc);
  gl.vertexAttribPointer(loc, comps, gl.FLOAT, false, stride, offset);
  gl.vertexAttribDivisor(loc, divisor);
}

// Points the per-instance attribute `name` (absent from the program: nothing) at buf from byte
// `offset`: floats, or normalized unsigned bytes. Without buf the array is off and the constant
// (1, 1, 1, 1) applies (white paint where a hierarchy has no colour).
export function instanceAttrib(gl: WebGL2RenderingContext, attribs: Map<string, number>, name: string, buf: WebGLBuffer | null | undefined, comps: number, bytes: boolean, offset = 0): void {
  const loc = attribs.get(name);
  if (loc === undefined || loc < 0) return;
  if (!buf) {
    gl.disableVertexAttribArray(loc);
    gl.vertexAttrib4f(loc, 1, 1, 1, 1);
    return;
  }
  gl.bindBuffer(gl.ARRAY_BUFFER, buf);
  gl.enableVertexAttribArray(loc);
  gl.vertexAttribPointer(loc, comps, bytes ? gl.UNSIGNED_BYTE : gl.FLOAT, bytes, 0, offset);
  gl.vertexAttribDivisor(loc, 1);
}

// The view, projection and one-light uniforms every program of proto/shaders reads.
export function setCameraUniforms(gl: WebGL2RenderingContext, p: Program, camera: THREE.PerspectiveCamera, light: THREE.Vector3): void {
  const u = (name: string) => p.uniforms.get(name) ?? null;
  gl.uniformMatrix4fv(u('u_view'), false, camera.matrixWorldInverse.elements);
  gl.uniformMatrix4fv(u('u_projection'), false, camera.projectionMatrix.elements);
  gl.uniform1i(u('u_light_count'), 1);
  const dirs = new Float32Array(12);
  dirs.set([light.x, light.y, light.z]);
  gl.uniform3fv(u('u_light_dir[0]'), dirs);
  gl.uniform1fv(u('u_light_intensity[0]'), new Float32Array([1, 0, 0, 0]));
}

// The whole viewport cleared to the paper colour and the depth cleared; depth tested (LESS) and
// written, no face culling.
export function clearFrame(gl: WebGL2RenderingContext, width: number, height: number, paper: readonly number[]): void {
  gl.viewport(0, 0, width, height);
  gl.clearColor(paper[0], paper[1], paper[2], 1);
  gl.clearDepth(1);
  gl.depthMask(true);
  gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
  gl.disable(gl.CULL_FACE);
  gl.enable(gl.DEPTH_TEST);
  gl.depthFunc(gl.LESS);
}

// Forces the GPU to finish (a 1-pixel read), for frame-time measurements.
export function finishGpu(gl: WebGL2RenderingContext): void {
  const px = new Uint8Array(4);
  gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
}
