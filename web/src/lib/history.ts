// The history table's metric columns: which metrics to show and how one cell reads.
import type { HistoryRow, MetricEntry } from './types';
import { fmtNum } from './format';
import { metricUnit } from './metrics';

/** Metrics shown by default (the rest are offered in the column menu). */
export const DEFAULT_COLUMNS = ['rmse', 'settling_time', 'tv', 'u_max'];

/** The metric keys present in any row, in the order they first appear. */
export function metricNames(rows: HistoryRow[]): string[] {
  const seen: string[] = [];
  for (const r of rows) for (const k of Object.keys(r.metrics ?? {})) if (!seen.includes(k)) seen.push(k);
  return seen;
}

/**
 * Which entries a metric column reads: the worst (largest |value|) over the entries of one
 * space and unit — never mixing joints with task axes, rad with m, or N·m with N — or one
 * entry (1-based within its space). Written as "joint:rad", "task:m", "joint#2", "task#3".
 */
export interface EntrySel {
  space: 'joint' | 'task';
  unit?: string;
  index?: number;
}

export const DEFAULT_SEL = 'joint:rad';

export function parseEntrySel(v: string | undefined | null): EntrySel {
  const m = /^(joint|task)(?::([^#]*))?(?:#(\d+))?$/.exec(v ?? '');
  if (!m) return { space: 'joint', unit: 'rad' };
  const sel: EntrySel = { space: m[1] as 'joint' | 'task' };
  if (m[2]) sel.unit = m[2];
  if (m[3]) sel.index = Number(m[3]);
  return sel;
}

/** The options of the "metrics of" menu. */
export function entryOptions(dof: number, axes: string[]): { value: string; label: string }[] {
  return [
    { value: 'joint:rad', label: 'the worst joint (rad, N·m)' },
    { value: 'joint:m', label: 'the worst joint in m (a cart: m, N)' },
    { value: 'task:m', label: 'the worst task axis (m, N)' },
    ...Array.from({ length: dof }, (_, i) => ({ value: `joint#${i + 1}`, label: `joint ${i + 1}` })),
    ...axes.map((a, i) => ({ value: `task#${i + 1}`, label: `task axis ${a}` })),
  ];
}

/** Query parameters of GET /api/history for a selection (space, unit, joint). */
export function entrySelParams(sel: EntrySel): Record<string, string> {
  const p: Record<string, string> = { space: sel.space };
  if (sel.unit) p.unit = sel.unit;
  if (sel.index) p.joint = String(sel.index);
  return p;
}

/** What entry i of a row is (older servers send no entries: joints, units unknown). */
export function entriesOf(r: HistoryRow): MetricEntry[] {
  if (r.entries?.length) return r.entries;
  const n = Math.max(0, ...Object.values(r.metrics ?? {}).map((v) => v.length));
  return Array.from({ length: n }, (_, i) => ({ name: r.joints?.[i] ?? `joint ${i + 1}`, space: 'joint', unit: '', effort_unit: '' }));
}

/**
 * One cell: the selected entry's value, or the largest |value| over the selected space and
 * unit (what the server sorts by); the title lists every entry with its unit.
 */
export function metricCell(r: HistoryRow, key: string, sel: EntrySel = parseEntrySel(DEFAULT_SEL)): { text: string; title: string; value: number | null; unit: string } {
  const vals = r.metrics?.[key] ?? [];
  const entries = entriesOf(r);
  const unitOf = (e: MetricEntry | undefined) => (e ? metricUnit(key, e.unit, e.effort_unit) : '');
  const title = vals.map((v, i) => `${entries[i]?.name ?? `joint ${i + 1}`}: ${fmtNum(v)}${unitOf(entries[i]) ? ' ' + unitOf(entries[i]) : ''}`).join(', ');
  let v: number | null = null;
  let unit = '';
  let k = 0;
  vals.forEach((x, i) => {
    const e = entries[i] ?? { name: '', space: 'joint', unit: '', effort_unit: '' };
    if (e.space !== sel.space) return;
    k++;
    if (sel.index !== undefined) {
      if (k === sel.index && typeof x === 'number') [v, unit] = [x, unitOf(e)];
      return;
    }
    if (sel.unit && e.unit && e.unit !== sel.unit) return;
    if (typeof x === 'number' && Number.isFinite(x) && (v === null || Math.abs(x) > Math.abs(v))) [v, unit] = [x, unitOf(e)];
  });
  return { text: v === null ? '—' : sel.index !== undefined && unit ? `${fmtNum(v)} ${unit}` : fmtNum(v), title, value: v, unit };
}

/** Tags typed as "a, b c, d" → ["a", "b c", "d"] (trimmed, unique). */
export function parseTags(text: string): string[] {
  return [...new Set(text.split(',').map((t) => t.trim()).filter(Boolean))];
}

/** The gains of a row as short text: "k 3, 4 · lambda 10". */
export function gainsText(params: Record<string, number[]>): string {
  return Object.entries(params ?? {})
    .map(([k, v]) => `${k} ${v.map((x) => fmtNum(x, 3)).join(', ')}`)
    .join(' · ');
}
