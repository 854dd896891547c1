// Studies in the dashboard (docs/api.md "Studies"): the shapes labd sends, and the pure
// computations of the study page — which numbers a run offers to plot, the Pareto front of
// two of them, a heat map over two gains, shares of runs that diverged or broke conditions,
// and a histogram over the sampled plants.

export type StudyStatus = 'queued' | 'running' | 'complete' | 'interrupted' | 'failed' | string;

export interface StudyProgress {
  type: 'progress' | 'end';
  study: number;
  name: string;
  status: StudyStatus;
  done: number;
  total: number;
  ran: number;
  rate: number;
  eta: number;
  elapsed: number;
  infeasible: number;
  diverged: number;
  jobs: number;
  error?: string;
}

export interface StudyTally {
  runs: number;
  feasible: number;
  infeasible: number;
  diverged: number;
  not_completed: number;
  conditions_fail: number;
}

export interface StudyRun {
  index: number;
  point: number;
  plant: number;
  seed: number;
  params: Record<string, number>;
  plant_values: Record<string, number>;
  status: string;
  t_end: number;
  steps: number;
  cause: string;
  conditions_hold: boolean;
  feasible: boolean;
  violations: string[];
  objective: number | null;
  objectives: (number | null)[];
  metrics: Record<string, (number | null)[]>;
  axis_metrics?: Record<string, (number | null)[]>;
  run_id: number | null;
}

export interface StudyRunDetail extends StudyRun {
  scenario: string;
  controller: string;
  gains: Record<string, number[]> | null;
  gains_note?: string;
  duration?: number;
  seed: number;
}

export interface StudySpec {
  id: string;
  scenario: string;
  controller: string;
  objectives?: { metric: string; joint?: string | number; axis?: string | number; weight?: number }[];
  [k: string]: unknown;
}

export interface StudySummary {
  id: number;
  name: string;
  kind: string;
  title: string;
  scenario: string;
  controller: string;
  total: number;
  done: number;
  status: StudyStatus;
  created_at: string;
  updated_at: string;
  stream: string;
  live: StudyProgress | null;
  spec?: StudySpec;
  tally?: StudyTally;
  best?: StudyRun[];
}

/** A number of a run to plot: the objective, one objective term, or a metric reduced over joints or axes. */
export interface Measure {
  key: string;
  label: string;
  value(r: StudyRun): number | null;
}

const finite = (v: unknown): v is number => typeof v === 'number' && Number.isFinite(v);

function reduceMax(v: (number | null)[] | undefined): number | null {
  if (!v || v.length === 0) return null;
  let m = -Infinity;
  for (const x of v) {
    if (!finite(x)) return null;
    m = Math.max(m, x);
  }
  return m;
}

/** The label of an objective as the study writes it: "settling_time.max", "rmse.z". */
export function objectiveLabel(o: NonNullable<StudySpec['objectives']>[number]): string {
  if (o.axis !== undefined) {
    const a = String(o.axis);
    return `${o.metric}.${['max', 'min', 'mean', 'sum', 'rms'].includes(a) ? `axes.${a}` : a}`;
  }
  return `${o.metric}.${o.joint ?? 'max'}`;
}

const AXIS_NAMES = ['x', 'y', 'z'];

/** Everything a study's runs offer to plot, in a stable order (objective first). */
export function measures(runs: StudyRun[], spec?: StudySpec): Measure[] {
  const out: Measure[] = [{ key: 'objective', label: 'objective', value: (r) => (finite(r.objective) ? r.objective : null) }];
  (spec?.objectives ?? []).forEach((o, i) => {
    const label = objectiveLabel(o);
    out.push({ key: `obj:${i}`, label: `objective term ${label}`, value: (r) => (finite(r.objectives?.[i]) ? (r.objectives[i] as number) : null) });
  });
  const first = runs[0];
  if (!first) return out;
  for (const name of Object.keys(first.metrics ?? {})) {
    const n = first.metrics[name]?.length ?? 0;
    out.push({ key: `m:${name}:max`, label: `${name} (largest over joints)`, value: (r) => reduceMax(r.metrics?.[name]) });
    for (let j = 0; j < n; j++) out.push({ key: `m:${name}:${j}`, label: `${name} joint ${j + 1}`, value: (r) => (finite(r.metrics?.[name]?.[j]) ? (r.metrics[name][j] as number) : null) });
  }
  for (const name of Object.keys(first.axis_metrics ?? {})) {
    const n = first.axis_metrics?.[name]?.length ?? 0;
    out.push({ key: `a:${name}:max`, label: `${name} (largest over axes)`, value: (r) => reduceMax(r.axis_metrics?.[name]) });
    for (let a = 0; a < n; a++)
      out.push({ key: `a:${name}:${a}`, label: `${name} axis ${AXIS_NAMES[a] ?? a + 1}`, value: (r) => (finite(r.axis_metrics?.[name]?.[a]) ? (r.axis_metrics![name][a] as number) : null) });
  }
  return out;
}

/** The varied gains of a study (the keys of its runs' params). */
export function gainAxes(runs: StudyRun[]): string[] {
  const s = new Set<string>();
  for (const r of runs.slice(0, 50)) for (const k of Object.keys(r.params ?? {})) s.add(k);
  return [...s].sort();
}

/** Indices (into `pts`) of the points no other point beats on both coordinates (both minimised), by x. */
export function paretoFront(pts: { x: number; y: number }[]): number[] {
  const order = pts.map((_, i) => i).sort((a, b) => pts[a].x - pts[b].x || pts[a].y - pts[b].y);
  const front: number[] = [];
  let bestY = Infinity;
  for (const i of order) {
    if (pts[i].y < bestY) {
      front.push(i);
      bestY = pts[i].y;
    }
  }
  return front;
}

export interface Shares {
  runs: number;
  diverged: number;
  conditionsFail: number;
  infeasible: number;
  notCompleted: number;
}

export function shares(runs: StudyRun[]): Shares {
  const s: Shares = { runs: runs.length, diverged: 0, conditionsFail: 0, infeasible: 0, notCompleted: 0 };
  for (const r of runs) {
    if (r.status === 'diverged') s.diverged++;
    if (r.status !== 'completed') s.notCompleted++;
    if (!r.conditions_hold) s.conditionsFail++;
    if (!r.feasible) s.infeasible++;
  }
  return s;
}

/** "12.5 %" of n over total ("—" for none). */
export function percent(n: number, total: number): string {
  if (!total) return '—';
  const p = (100 * n) / total;
  return `${p === 0 || p === 100 ? p.toFixed(0) : p < 0.1 ? p.toFixed(2) : p.toFixed(1)} %`;
}

export interface HeatCell {
  i: number;
  j: number;
  mean: number | null;
  runs: number;
  diverged: number;
  infeasible: number;
}

export interface HeatMap {
  xs: number[];
  ys: number[];
  /** binned: xs/ys are bin centres of continuous values; else the distinct levels */
  binned: boolean;
  cells: HeatCell[];
  min: number;
  max: number;
}

function levels(values: number[], maxLevels: number): { centres: number[]; index: (v: number) => number; binned: boolean } {
  const distinct = [...new Set(values)].sort((a, b) => a - b);
  if (distinct.length <= maxLevels) {
    const at = new Map(distinct.map((v, i) => [v, i]));
    return { centres: distinct, index: (v) => at.get(v) ?? -1, binned: false };
  }
  const lo = distinct[0];
  const hi = distinct[distinct.length - 1];
  const log = lo > 0 && hi / lo > 50;
  const f = (v: number) => (log ? Math.log(v) : v);
  const a = f(lo);
  const w = (f(hi) - a) / maxLevels || 1;
  const centres = Array.from({ length: maxLevels }, (_, k) => (log ? Math.exp(a + (k + 0.5) * w) : a + (k + 0.5) * w));
  return { centres, index: (v) => Math.min(maxLevels - 1, Math.max(0, Math.floor((f(v) - a) / w))), binned: true };
}

/**
 * A heat map of `measure` over gains `gx` × `gy`: each cell holds the mean over its runs (the
 * plant samples and seeds of that gain point, or of the points in a bin) of the runs where it
 * is defined, and how many of them diverged or were infeasible.
 */
export function heatMap(runs: StudyRun[], gx: string, gy: string, measure: Measure, maxLevels = 16): HeatMap {
  const withBoth = runs.filter((r) => finite(r.params?.[gx]) && finite(r.params?.[gy]));
  const lx = levels(withBoth.map((r) => r.params[gx]), maxLevels);
  const ly = levels(withBoth.map((r) => r.params[gy]), maxLevels);
  const acc = new Map<number, HeatCell & { sum: number; defined: number }>();
  for (const r of withBoth) {
    const i = lx.index(r.params[gx]);
    const j = ly.index(r.params[gy]);
    const k = j * lx.centres.length + i;
    let c = acc.get(k);
    if (!c) acc.set(k, (c = { i, j, mean: null, runs: 0, diverged: 0, infeasible: 0, sum: 0, defined: 0 }));
    c.runs++;
    if (r.status === 'diverged') c.diverged++;
    if (!r.feasible) c.infeasible++;
    const v = measure.value(r);
    if (v !== null) {
      c.sum += v;
      c.defined++;
    }
  }
  let min = Infinity;
  let max = -Infinity;
  const cells: HeatCell[] = [];
  for (const c of acc.values()) {
    const mean = c.defined ? c.sum / c.defined : null;
    if (mean !== null) {
      min = Math.min(min, mean);
      max = Math.max(max, mean);
    }
    cells.push({ i: c.i, j: c.j, mean, runs: c.runs, diverged: c.diverged, infeasible: c.infeasible });
  }
  return { xs: lx.centres, ys: ly.centres, binned: lx.binned || ly.binned, cells, min: Number.isFinite(min) ? min : 0, max: Number.isFinite(max) ? max : 1 };
}

export interface Histogram {
  edges: number[];
  counts: number[];
  undefined: number;
  values: number;
}

/** A histogram of the defined values in `bins` equal bins (one bin when all values are equal). */
export function histogram(values: (number | null)[], bins = 20): Histogram {
  const vs = values.filter(finite);
  const undef = values.length - vs.length;
  if (vs.length === 0) return { edges: [], counts: [], undefined: undef, values: 0 };
  let lo = Infinity;
  let hi = -Infinity;
  for (const v of vs) {
    lo = Math.min(lo, v);
    hi = Math.max(hi, v);
  }
  if (hi === lo) return { edges: [lo, hi], counts: [vs.length], undefined: undef, values: vs.length };
  const n = Math.max(1, Math.min(bins, Math.ceil(Math.sqrt(vs.length)) + 1));
  const w = (hi - lo) / n;
  const counts = new Array<number>(n).fill(0);
  for (const v of vs) counts[Math.min(n - 1, Math.floor((v - lo) / w))]++;
  return { edges: Array.from({ length: n + 1 }, (_, k) => lo + k * w), counts, undefined: undef, values: vs.length };
}

/**
 * The runs of one gain point (every plant sample and seed): what the histogram shows "over the
 * sampled plants". Default point: the best feasible run's, else the first.
 */
export function pointRuns(runs: StudyRun[], point: number): StudyRun[] {
  return runs.filter((r) => r.point === point);
}

export function bestRun(runs: StudyRun[]): StudyRun | null {
  let best: StudyRun | null = null;
  for (const r of runs) if (r.feasible && finite(r.objective) && (!best || (r.objective as number) < (best.objective as number))) best = r;
  return best;
}

/** "k = 8, W = 50" */
export function gainsText(params: Record<string, number>): string {
  return Object.entries(params)
    .map(([k, v]) => `${k} = ${Number(v.toPrecision(4))}`)
    .join(', ');
}

/** "1 m 05 s" for an ETA in seconds. */
/** A study still running or queued cannot be deleted: labd refuses; the page says to cancel it first. */
export function deleteBlocked(status: string): string {
  return status === 'running' || status === 'queued' ? 'Cancel the study first' : '';
}

export function etaText(s: number): string {
  if (!Number.isFinite(s) || s <= 0) return '—';
  if (s < 60) return `${Math.ceil(s)} s`;
  const m = Math.floor(s / 60);
  if (m < 60) return `${m} min ${String(Math.round(s % 60)).padStart(2, '0')} s`;
  return `${Math.floor(m / 60)} h ${String(m % 60).padStart(2, '0')} min`;
}

/** A small study to start from in the dashboard: a grid over SMC's two gains on two sampled plants. */
export const EXAMPLE_STUDY = {
  id: 'smc-k-W',
  title: 'SMC: reaching gain k against boundary gain W, on two plants',
  scenario: 'ch2-regulation',
  controller: 'smc',
  duration: 2,
  params: { lambda: 10 },
  design: {
    sampling: 'grid',
    gains: { k: { min: 2, max: 20, steps: 4 }, W: { min: 20, max: 200, steps: 4, log: true } },
    plants: { count: 2, sampling: 'random', seed: 7, vary: { m2: { scale: { uniform: [0.8, 1.2] } } } },
  },
  objectives: [
    { metric: 'settling_time', joint: 'max', weight: 1 },
    { metric: 'tv', joint: 'sum', weight: 1e-6 },
  ],
  constraints: { conditions: 'all', divergence: false },
};
