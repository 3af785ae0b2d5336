// Tiny DOM helpers (no framework: the pages are small).
export function h<K extends keyof HTMLElementTagNameMap>(
  tag: K,
  attrs: Record<string, string | number | boolean | undefined> = {},
  ...children: (Node | string | null | undefined)[]
): HTMLElementTagNameMap[K] {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === false) continue;
    if (k === 'class') el.className = String(v);
    else if (k === 'text') el.textContent = String(v);
    else el.setAttribute(k, v === true ? '' : String(v));
  }
  for (const c of children) if (c !== null && c !== undefined) el.append(c);
  return el;
}

// A labelled form field: the label's text, the input, and an optional element after it.
export function field(label: string, input: HTMLElement, extra?: HTMLElement | null): HTMLLabelElement {
  return h('label', { class: 'field' }, h('span', { text: label }), input, extra ?? null);
}

export function formatTime(v: string | number | undefined): string {
  if (v === undefined || v === null || v === '' || v === 0) return '';
  const d = typeof v === 'number' ? new Date(v > 1e12 ? v : v * 1000) : new Date(v);
  return Number.isNaN(d.getTime()) ? String(v) : d.toLocaleString();
}
