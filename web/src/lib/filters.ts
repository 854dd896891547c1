// Run-history filters ↔ query string of GET /api/runs.
import type { RunSummary } from './types';

export interface HistoryFilters {
  scenario?: string;
  controller?: string;
  status?: string;
  /** inclusive local dates "YYYY-MM-DD" */
  from?: string;
  to?: string;
  /** a tag, exactly */
  tag?: string;
  /** search words and gain conditions: "smc k>2 tuned" */
  q?: string;
  /** "id", "duration" or a metric name */
  sort?: string;
  order?: 'asc' | 'desc';
  /** 1-based joint of the sorted metric; empty = the largest over the joints */
  joint?: string;
  limit?: number;
  offset?: number;
}

/**
 * Query string for GET /api/runs. The API filters on scenario/controller/status and pages with
 * limit/offset; it has no date parameters, so date filtering happens on the client (see
 * filterByDate) and, when a date range is set, the newest 500 runs are fetched and paged locally.
 */
/** labd serves at most 500 runs per page (limit ∈ [1, 500]). */
export const DATED_LIMIT = 500;

export function historyQuery(f: HistoryFilters): string {
  const p = new URLSearchParams();
  if (f.scenario) p.set('scenario', f.scenario);
  if (f.controller) p.set('controller', f.controller);
  if (f.status) p.set('status', f.status);
  if (f.tag) p.set('tag', f.tag);
  if (f.q) p.set('q', f.q);
  if (f.sort && f.sort !== 'id') p.set('sort', f.sort);
  if (f.order) p.set('order', f.order);
  if (f.joint) p.set('joint', f.joint);
  const dated = !!(f.from || f.to);
  p.set('limit', String(dated ? DATED_LIMIT : Math.min(f.limit ?? 50, DATED_LIMIT)));
  p.set('offset', String(dated ? 0 : f.offset ?? 0));
  return p.toString();
}

function dayStart(d: string): number {
  const [y, m, dd] = d.split('-').map(Number);
  return new Date(y, (m ?? 1) - 1, dd ?? 1).getTime();
}

/** Runs created within [from, to] (local calendar days, both inclusive). */
export function filterByDate<T extends Pick<RunSummary, 'created_at'>>(runs: T[], from?: string, to?: string): T[] {
  const lo = from ? dayStart(from) : -Infinity;
  const hi = to ? dayStart(to) + 86_400_000 : Infinity;
  return runs.filter((r) => {
    const t = new Date(r.created_at).getTime();
    return Number.isFinite(t) && t >= lo && t < hi;
  });
}

/** Filters as a location hash query ("#/history?scenario=..."), empty values omitted. */
export function filtersToHash(f: HistoryFilters): string {
  const p = new URLSearchParams();
  for (const [k, v] of Object.entries(f)) if (v !== undefined && v !== '' && !(k === 'offset' && v === 0)) p.set(k, String(v));
  const s = p.toString();
  return s ? `?${s}` : '';
}

export function filtersFromHash(q: string): HistoryFilters {
  const p = new URLSearchParams(q.startsWith('?') ? q.slice(1) : q);
  const f: HistoryFilters = {};
  for (const k of ['scenario', 'controller', 'status', 'from', 'to', 'tag', 'q', 'sort', 'joint'] as const) {
    const v = p.get(k);
    if (v) f[k] = v;
  }
  const o = p.get('order');
  if (o === 'asc' || o === 'desc') f.order = o;
  const lim = Number(p.get('limit'));
  if (lim > 0) f.limit = lim;
  const off = Number(p.get('offset'));
  if (off > 0) f.offset = off;
  return f;
}

/** Page info text: "21–40 of 57". */
export function pageText(offset: number, count: number, total: number): string {
  if (total === 0 || count === 0) return `0 of ${total}`;
  return `${offset + 1}–${offset + count} of ${total}`;
}
