// Metrics tables: ordering and "best value" highlighting for comparisons.
import type { JointMetrics } from './types';

/** Order of SPEC 5 (labd's JSON order); unknown keys follow in their own order. */
export const METRIC_ORDER = [
  'rise_time',
  'peak_time',
  'overshoot',
  'undershoot',
  'undershoot_time',
  'settling_time',
  'e_ss',
  'rmse',
  'rmse_ss',
  'masse',
  'e_peak',
  'u_norm',
  'u_rms',
  'u_max',
  'tv',
];

/** Unit of a metric for an entry in `unit` with effort in `effort`: times in s, effort metrics in the effort unit. */
export function metricUnit(key: string, unit: string, effort: string): string {
  if (/_time$/.test(key)) return 's';
  if (/^(u_|tv$)/.test(key)) return effort;
  return unit;
}

/** Metric keys present in any of the tables, in METRIC_ORDER first. */
export function metricKeys(tables: (JointMetrics[] | null | undefined)[]): string[] {
  const seen = new Set<string>();
  for (const t of tables) for (const j of t ?? []) for (const k of Object.keys(j.metrics ?? {})) seen.add(k);
  const known = METRIC_ORDER.filter((k) => seen.has(k));
  const rest = [...seen].filter((k) => !METRIC_ORDER.includes(k));
  return [...known, ...rest];
}

/**
 * Indices of the best values: lower magnitude is better for every metric (errors, times,
 * overshoot, effort). Null/undefined/NaN values are never best; ties are all best; with
 * fewer than two defined values nothing is highlighted (there is nothing to compare).
 */
export function bestIndices(values: (number | null | undefined)[]): Set<number> {
  const out = new Set<number>();
  let best = Infinity;
  let defined = 0;
  values.forEach((v) => {
    if (typeof v !== 'number' || !Number.isFinite(v)) return;
    defined++;
    best = Math.min(best, Math.abs(v));
  });
  if (defined < 2) return out;
  const tol = Math.max(Math.abs(best) * 1e-12, 0);
  values.forEach((v, i) => {
    if (typeof v === 'number' && Number.isFinite(v) && Math.abs(v) - best <= tol) out.add(i);
  });
  return out;
}

export interface ComparisonRow {
  /** the entry's name, with "(task axis)" for a task-space axis */
  joint: string;
  space: string;
  metric: string;
  /** unit of this metric on this entry (s, rad, m, N·m, N) */
  unit: string;
  values: (number | null)[];
  reasons: (string | null)[];
  best: Set<number>;
}

/**
 * Rows (entry × metric) of a side-by-side comparison of several runs' metrics. Entries match
 * by space, name and units, so a cart's y (m, N) and a task axis y (m, N), or a joint in rad
 * and one in m, are never compared in one row.
 */
export function comparisonRows(runs: (JointMetrics[] | null | undefined)[]): ComparisonRow[] {
  const keys = metricKeys(runs);
  const keyOf = (j: JointMetrics) => `${j.space === 'task' ? 'task' : 'joint'}|${j.name}|${j.unit ?? ''}|${j.effort_unit ?? ''}`;
  const entries = new Map<string, JointMetrics>();
  for (const r of runs) for (const j of r ?? []) if (!entries.has(keyOf(j))) entries.set(keyOf(j), j);
  const rows: ComparisonRow[] = [];
  for (const [key, e] of entries) {
    const space = e.space === 'task' ? 'task' : 'joint';
    for (const metric of keys) {
      const of = (r: JointMetrics[] | null | undefined) => r?.find((j) => keyOf(j) === key);
      const values = runs.map((r) => {
        const v = of(r)?.metrics?.[metric];
        return typeof v === 'number' ? v : null;
      });
      const reasons = runs.map((r) => of(r)?.reasons?.[metric] ?? null);
      rows.push({ joint: space === 'task' ? `${e.name} (task axis)` : e.name, space, metric, unit: metricUnit(metric, e.unit ?? '', e.effort_unit ?? ''), values, reasons, best: bestIndices(values) });
    }
  }
  return rows;
}

export interface EntryGroup {
  space: string;
  unit: string;
  effort: string;
  /** index of the first entry and how many follow */
  start: number;
  count: number;
  label: string;
}

/**
 * A run's metric entries in groups of one space and units, in order (the joints, then the
 * task axes): a table shows each group under its own heading so that rad and m, N·m and N are
 * never read as one quantity. Entries of older servers (no space or units) form one joint group.
 */
export function entryGroups(metrics: JointMetrics[]): EntryGroup[] {
  const out: EntryGroup[] = [];
  metrics.forEach((m, i) => {
    const space = m.space === 'task' ? 'task' : 'joint';
    const unit = m.unit ?? '';
    const effort = m.effort_unit ?? '';
    const last = out[out.length - 1];
    if (last && last.space === space && last.unit === unit && last.effort === effort) last.count++;
    else out.push({ space, unit, effort, start: i, count: 1, label: '' });
  });
  for (const g of out) {
    const what = g.space === 'task' ? (g.count > 1 ? 'task-space axes' : 'task-space axis') : g.count > 1 ? 'joints' : 'joint';
    const units = g.unit ? (g.space === 'task' ? `error in ${g.unit}, effort = contact force in ${g.effort}` : `error in ${g.unit}, effort in ${g.effort}`) : '';
    g.label = units ? `${what} · ${units}` : what;
  }
  return out;
}
