// Colour drives the tone (issue 11) on the WebGL2 side: the optional `albedo` and `colour`
// attributes of hierarchy.drc, uploaded in chunk order, bound next to the other instance
// attributes, and the tone uniforms of proto/shaders/stipple.vert (u_tone, u_ink_from_colour).
// Kept apart from renderer.ts, which calls the three hooks below.
import { h } from '../pages/dom';
import { instanceAttrib } from './gl';

export type ToneMode = 'auto' | 'lighting' | 'colour' | 'both';

export interface ColourSettings {
  tone: ToneMode; // auto: both when the hierarchy has colour, lighting otherwise
  inkFromColour: boolean; // each stipple in its surface colour
}

export const defaultColourSettings: ColourSettings = { tone: 'auto', inkFromColour: false };

const TONES: readonly ToneMode[] = ['auto', 'lighting', 'colour', 'both'];

// URL keys `tone` and `inkc`; malformed values fall back to the defaults.
export function parseColourSettings(q: URLSearchParams): ColourSettings {
  const t = q.get('tone');
  const ink = q.get('inkc');
  return {
    tone: t !== null && (TONES as readonly string[]).includes(t) ? (t as ToneMode) : 'auto',
    inkFromColour: ink === '1' || ink === 'true',
  };
}

export function serializeColourSettings(s: ColourSettings, q: URLSearchParams): void {
  if (s.tone !== 'auto') q.set('tone', s.tone);
  if (s.inkFromColour) q.set('inkc', '1');
}

// The u_tone value: 0 lighting, 1 colour, 2 both.
export function toneUniform(s: ColourSettings, hasColour: boolean): number {
  const t = s.tone === 'auto' ? (hasColour ? 'both' : 'lighting') : s.tone;
  return t === 'colour' ? 1 : t === 'both' ? 2 : 0;
}

// Per point in chunk order (`order[j]` = hierarchy index of chunk slot j): albedo bytes and sRGB
// colour bytes; null when the hierarchy has none.
export function colourInChunkOrder(
  albedo: Uint8Array | undefined,
  colour: Uint8Array | undefined,
  order: ArrayLike<number>,
): { albedo: Uint8Array; colour: Uint8Array } | null {
  if (!albedo) return null;
  const n = order.length;
  const a = new Uint8Array(n);
  const c = new Uint8Array(3 * n).fill(255);
  for (let j = 0; j < n; ++j) {
    const i = order[j];
    a[j] = albedo[i];
    if (colour) {
      c[3 * j] = colour[3 * i];
      c[3 * j + 1] = colour[3 * i + 1];
      c[3 * j + 2] = colour[3 * i + 2];
    }
  }
  return { albedo: a, colour: c };
}

export class ColourLayer {
  private albedo: WebGLBuffer | null = null;
  private colour: WebGLBuffer | null = null;

  get hasColour(): boolean {
    return this.albedo !== null;
  }

  upload(gl: WebGL2RenderingContext, data: { albedo: Uint8Array; colour: Uint8Array } | null): void {
    if (this.albedo) gl.deleteBuffer(this.albedo);
    if (this.colour) gl.deleteBuffer(this.colour);
    this.albedo = this.colour = null;
    if (!data) return;
    const make = (bytes: Uint8Array) => {
      const b = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, b);
      gl.bufferData(gl.ARRAY_BUFFER, bytes, gl.STATIC_DRAW);
      return b;
    };
    this.albedo = make(data.albedo);
    this.colour = make(data.colour);
  }

  setUniforms(gl: WebGL2RenderingContext, uniforms: Map<string, WebGLUniformLocation>, s: ColourSettings): void {
    gl.uniform1i(uniforms.get('u_tone') ?? null, toneUniform(s, this.hasColour));
    gl.uniform1i(uniforms.get('u_ink_from_colour') ?? null, s.inkFromColour && this.hasColour ? 1 : 0);
  }

  // Points a_albedo / a_colour at the chunk starting at point `start` (normalized bytes); without
  // colour the arrays are off and the constant values 1 (white paint) apply.
  bind(gl: WebGL2RenderingContext, attribs: Map<string, number>, start: number): void {
    const one = (name: string, buf: WebGLBuffer | null, comps: number) => instanceAttrib(gl, attribs, name, buf, comps, true, start * comps);
    one('a_albedo', this.albedo, 1);
    one('a_colour', this.colour, 3);
  }
}

// The viewer's "Colour" fieldset: tone source and coloured ink.
export function colourControls(initial: ColourSettings, onChange: (s: ColourSettings) => void): HTMLElement {
  let s = { ...initial };
  const tone = h(
    'select',
    { name: 'tone' },
    h('option', { value: 'auto', text: 'Automatic' }),
    h('option', { value: 'lighting', text: 'Lighting' }),
    h('option', { value: 'colour', text: 'Colour' }),
    h('option', { value: 'both', text: 'Lighting × colour' }),
  );
  tone.value = s.tone;
  tone.addEventListener('change', () => {
    s = { ...s, tone: (TONES as readonly string[]).includes(tone.value) ? (tone.value as ToneMode) : 'auto' };
    onChange(s);
  });
  const ink = h('input', { type: 'checkbox', name: 'inkFromColour' });
  ink.checked = s.inkFromColour;
  ink.addEventListener('change', () => {
    s = { ...s, inkFromColour: ink.checked };
    onChange(s);
  });
  return h(
    'fieldset',
    {},
    h('legend', { text: 'Colour' }),
    h('label', { class: 'field' }, h('span', { text: 'Tone follows' }), tone),
    h('label', { class: 'check' }, ink, h('span', { text: 'Coloured ink' })),
  );
}
