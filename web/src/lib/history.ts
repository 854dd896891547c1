// The history table's metric columns: which metrics to show and how one cell reads.
import type { HistoryRow } from './types';
import { fmtNum } from './format';

/** Metrics shown by default (the rest are offered in the column menu). */
export const DEFAULT_COLUMNS = ['rmse', 'settling_time', 'tv', 'u_max'];

/** The metric keys present in any row, in the order they first appear. */
export function metricNames(rows: HistoryRow[]): string[] {
  const seen: string[] = [];
  for (const r of rows) for (const k of Object.keys(r.metrics ?? {})) if (!seen.includes(k)) seen.push(k);
  return seen;
}

/**
 * One cell: the joint's value, or with joint undefined the largest |value| over the joints
 * (the one the server sorts by); the title lists every joint.
 */
export function metricCell(r: HistoryRow, key: string, joint?: number): { text: string; title: string; value: number | null } {
  const vals = r.metrics?.[key] ?? [];
  const title = vals.map((v, i) => `${r.joints?.[i] ?? `joint ${i + 1}`}: ${fmtNum(v)}`).join(', ');
  let v: number | null = null;
  if (joint !== undefined) v = vals[joint - 1] ?? null;
  else
    for (const x of vals)
      if (typeof x === 'number' && Number.isFinite(x) && (v === null || Math.abs(x) > Math.abs(v))) v = x;
  return { text: fmtNum(v), title, value: v };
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
