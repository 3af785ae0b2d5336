// The scene viewer's URL state (pure): clip, time, playing, speed and one style per object.
// `style` lists the objects' styles in scene.json order, comma separated (object names are
// untrusted text that may hold commas, so the URL refers to objects by position); missing or
// unknown entries mean the object's default: scene.json's `style` (the build options' choice,
// issue 10), else `stippled`, as in the C++ renderer.
import { OBJECT_STYLES, type ObjectStyle } from './scene_renderer';

export interface SceneState {
  clip: number; // index into scene.json clips; -1: the rest pose (a scene without clips)
  time: number; // seconds into the clip, in [0, duration]
  playing: boolean;
  speed: number; // playback rate, 0.1 .. 4
  styles: ObjectStyle[];
}

export interface SceneInfo {
  objects: { name: string; style?: unknown }[]; // style: untrusted, checked by defaultStyle
  clips: { name: string; duration: number }[];
}

const isStyle = (v: unknown): v is ObjectStyle => (OBJECT_STYLES as readonly unknown[]).includes(v);

// Object k's style when the URL names none: the build's choice in scene.json, else stippled.
export function defaultStyle(info: SceneInfo, k: number): ObjectStyle {
  const st = info.objects[k]?.style;
  return isStyle(st) ? st : 'stippled';
}

const clamp = (v: number, lo: number, hi: number) => Math.min(hi, Math.max(lo, v));

export function parseSceneState(q: URLSearchParams, info: SceneInfo): SceneState {
  const clipName = q.get('clip');
  let clip = info.clips.length > 0 ? 0 : -1;
  if (clipName !== null) {
    const i = info.clips.findIndex((c) => c.name === clipName);
    if (i >= 0) clip = i;
  }
  const duration = clip >= 0 ? info.clips[clip].duration : 0;
  const t = Number(q.get('t') ?? 'x');
  const sp = Number(q.get('speed') ?? 'x');
  const given = (q.get('style') ?? '').split(',');
  const styles = info.objects.map((_, k) => (isStyle(given[k]) ? given[k] : defaultStyle(info, k)));
  return {
    clip,
    time: Number.isFinite(t) ? clamp(t, 0, duration) : 0,
    playing: q.get('play') === '1' && clip >= 0,
    speed: Number.isFinite(sp) && sp > 0 ? clamp(sp, 0.1, 4) : 1,
    styles,
  };
}

// Writes the non-default parts of the state into q.
export function serializeSceneState(s: SceneState, info: SceneInfo, q: URLSearchParams): void {
  if (s.clip > 0) q.set('clip', info.clips[s.clip].name);
  if (s.time > 0) q.set('t', String(Number(s.time.toFixed(3))));
  if (s.playing) q.set('play', '1');
  if (s.speed !== 1) q.set('speed', String(Number(s.speed.toFixed(2))));
  if (s.styles.some((st, k) => st !== defaultStyle(info, k))) q.set('style', s.styles.join(','));
}

// The time after `dt` seconds of playing at `speed`: clips loop.
export function advance(time: number, dt: number, speed: number, duration: number): number {
  if (!(duration > 0)) return 0;
  const t = time + dt * speed;
  return t - Math.floor(t / duration) * duration;
}
