// Event markers on the time plots: gain changes, scheduled plant changes, safety events — any
// kind the server sends, numbered in time order so the plots carry short tags and the legend
// (the event list) carries the words. Tags that would overprint stack in rows; beyond the
// rows that fit, neighbours collapse into one "+N" tag.
import type { RunEvent } from './types';

export interface MarkerEvent {
  /** 1-based number shown on the plot and in the legend */
  n: number;
  t: number;
  /** "gain", "plant", "safety", "limit", ... (from the event's kind; gain changes have none) */
  kind: string;
  /** short text for the legend, e.g. "k: 3, 4 → 0, 4" */
  text: string;
  /** what changed (a parameter name, "plant", the safety event's name) */
  name: string;
}

export interface PlantChange {
  t: number;
  scale?: Record<string, number>;
  set?: Record<string, number>;
  description?: string;
}

const num = (v: number) => String(Number(v.toPrecision(4)));
const list = (v: unknown) => (Array.isArray(v) ? v.map((x) => (typeof x === 'number' ? num(x) : String(x))).join(', ') : v === undefined || v === null ? '' : String(v));

/** Kind of a run event: gain changes have no kind (older servers) or "gain". */
export function eventKind(e: RunEvent & { kind?: string }): string {
  return e.kind && e.kind.length ? e.kind : 'gain';
}

/** Plant changes scheduled by a scenario (plant.changes), none on the ideal (nominal) plant. */
export function plantChanges(plant: unknown): PlantChange[] {
  const ch = (plant as { changes?: unknown } | null)?.changes;
  if (!Array.isArray(ch)) return [];
  return ch.filter((c): c is PlantChange => !!c && typeof (c as PlantChange).t === 'number');
}

function plantText(c: PlantChange): string {
  const parts: string[] = [];
  if (c.scale) parts.push(Object.entries(c.scale).map(([k, v]) => `${k} ×${num(v)}`).join(', '));
  if (c.set) parts.push(Object.entries(c.set).map(([k, v]) => `${k} = ${num(v)}`).join(', '));
  return parts.join('; ') || c.description || 'plant change';
}

/**
 * One list of markers from the run's events and the scenario's plant changes, in time order and
 * numbered 1..N. Safety or other events carry `kind`; their text uses whatever fields they have.
 */
export function markerEvents(events: (RunEvent & Record<string, unknown>)[], plant: PlantChange[], tMax = Infinity): MarkerEvent[] {
  const out: Omit<MarkerEvent, 'n'>[] = [];
  for (const e of events) {
    const kind = eventKind(e as RunEvent & { kind?: string });
    let text: string;
    // A change the start request scheduled ("Run again" repeating a run's changes) says so.
    if (kind === 'gain') text = `${e.name}: ${list(e.old)} → ${list(e.new)}${e.scheduled === true ? ' (scheduled)' : ''}`;
    else {
      const extra = Object.entries(e)
        .filter(([k, v]) => !['t', 'kind', 'name', 'old', 'new', 'scheduled'].includes(k) && v !== null && v !== undefined && typeof v !== 'object')
        .map(([k, v]) => `${k} ${typeof v === 'number' ? num(v) : String(v)}`);
      text = [e.name || kind, ...extra].join(' · ');
    }
    out.push({ t: e.t, kind, name: e.name || kind, text });
  }
  for (const c of plant) if (c.t <= tMax) out.push({ t: c.t, kind: 'plant', name: 'plant', text: plantText(c) });
  out.sort((a, b) => a.t - b.t);
  return out.map((m, i) => ({ ...m, n: i + 1 }));
}

export interface TagLayout {
  /** x of the marker line, px */
  x: number;
  /** row of the tag (0 = top) */
  row: number;
  /** the tag's text: the marker's number, or "3–7" for a collapsed group */
  label: string;
  /** numbers of the markers behind this tag */
  members: number[];
  kind: string;
}

/**
 * Places tags of width `tagWidth(label)` px above marker lines at x (px, sorted or not) in at
 * most `rows` rows so that no two tags overlap; markers that fit in no row merge with the tag
 * before them (one tag "a–b" for the run of markers it covers).
 */
export function layoutTags(items: { x: number; n: number; kind: string }[], rows: number, tagWidth: (label: string) => number, gap = 2): TagLayout[] {
  const sorted = items.slice().sort((a, b) => a.x - b.x || a.n - b.n);
  const rowEnd: number[] = Array.from({ length: Math.max(1, rows) }, () => -Infinity);
  const out: TagLayout[] = [];
  for (const it of sorted) {
    const label = String(it.n);
    const w = tagWidth(label);
    let placed = false;
    const prev = out[out.length - 1];
    const inGroup = prev && prev.members.length > 1 && it.x < rowEnd[prev.row] + gap;
    for (let r = 0; r < rowEnd.length && !inGroup; r++) {
      if (it.x >= rowEnd[r] + gap) {
        out.push({ x: it.x, row: r, label, members: [it.n], kind: it.kind });
        rowEnd[r] = it.x + w;
        placed = true;
        break;
      }
    }
    if (placed) continue;
    // collapse into the last tag: it now covers a range of numbers
    const last = out[out.length - 1];
    last.members.push(it.n);
    const lo = Math.min(...last.members);
    const hi = Math.max(...last.members);
    last.label = last.members.length === hi - lo + 1 ? `${lo}–${hi}` : `${lo}+${last.members.length - 1}`;
    if (last.kind !== it.kind) last.kind = 'mixed';
    rowEnd[last.row] = Math.max(rowEnd[last.row], last.x + tagWidth(last.label));
  }
  return out;
}

/**
 * Per-plot markers from a run's metrics: rise and settling time on each joint's error plot
 * (e1, e2, ...) and on each task-space axis's error plot (task-ex1, ...).
 */
export function metricMarkers(metrics: { metrics: Record<string, number | null>; space?: string }[] | null | undefined): Map<string, { t: number; label: string; kind: string }[]> {
  const local = new Map<string, { t: number; label: string; kind: string }[]>();
  const count: Record<string, number> = {};
  (metrics ?? []).forEach((jm) => {
    const space = jm.space === 'task' ? 'task' : 'joint';
    const k = (count[space] = (count[space] ?? 0) + 1);
    const ms: { t: number; label: string; kind: string }[] = [];
    const rise = jm.metrics?.rise_time;
    const settle = jm.metrics?.settling_time;
    if (typeof rise === 'number' && Number.isFinite(rise)) ms.push({ t: rise, label: `rise ${rise.toFixed(2)} s`, kind: 'metric' });
    if (typeof settle === 'number' && Number.isFinite(settle)) ms.push({ t: settle, label: `settled ${settle.toFixed(2)} s`, kind: 'metric' });
    if (ms.length) local.set(space === 'task' ? `task-ex${k}` : `e${k}`, ms);
  });
  return local;
}
