// The nearest gains that satisfy every stability condition, found from the conditions
// endpoint alone (the conditions are sufficient, not necessary; a preset's own gains may
// fail them). Gains move in log space (×2 / ÷2 steps, greedy on the total relative
// violation), then each moved gain is bisected back toward its starting value while every
// condition still holds, and the result is rounded to three significant digits when that
// keeps the conditions. Bounded: at most `budget` evaluations.
import type { ConditionsResult, ParamSpec } from './types';
import type { ParamValues } from './schema';

export type Evaluate = (values: ParamValues) => Promise<ConditionsResult>;

interface Coord {
  name: string;
  index: number;
  lo: number;
  hi: number;
}

export interface NearestResult {
  values: ParamValues;
  /** names of the parameters that changed */
  changed: string[];
  evaluations: number;
}

function coordsOf(specs: ParamSpec[], values: ParamValues): Coord[] {
  const out: Coord[] = [];
  for (const s of specs) {
    if (/\bwhole number|\binteger\b|\bnumber of\b/i.test(s.description ?? '')) continue;
    // assumptions of the analysis (bounds on disturbances, ...) are not gains: they stay as they are
    if (/^analysis only\b/i.test(s.description ?? '')) continue;
    (values[s.name] ?? []).forEach((v, index) => {
      if (!(v > 0) || !Number.isFinite(v)) return;
      const lo = typeof s.min === 'number' && Number.isFinite(s.min) ? Math.max(s.min, 0) : 0;
      const hi = typeof s.max === 'number' && Number.isFinite(s.max) ? s.max : Infinity;
      out.push({ name: s.name, index, lo, hi });
    });
  }
  return out;
}

const clone = (v: ParamValues): ParamValues => Object.fromEntries(Object.entries(v).map(([k, a]) => [k, a.slice()]));

/** Relative violation: 0 when every condition holds. */
function violation(r: ConditionsResult, scale: Map<string, number>): number {
  let v = 0;
  for (const c of r.conditions) {
    if (c.holds) continue;
    const m = typeof c.margin === 'number' && Number.isFinite(c.margin) ? -c.margin : 1;
    v += Math.max(m, 1e-12) / (scale.get(c.id) ?? 1) + 1e-9;
  }
  return v;
}

function within(c: Coord, v: number): number {
  const lo = c.lo > 0 ? c.lo : 0;
  return Math.min(c.hi, Math.max(v, lo > 0 ? lo * (1 + 1e-9) : v));
}

export async function nearestSatisfying(specs: ParamSpec[], start: ParamValues, evaluate: Evaluate, budget = 800): Promise<NearestResult | null> {
  let evals = 0;
  const ev = async (v: ParamValues) => {
    evals++;
    return evaluate(v);
  };
  const r0 = await ev(start);
  if (r0.all_hold || r0.conditions.every((c) => c.holds)) return null;
  const scale = new Map<string, number>();
  for (const c of r0.conditions) scale.set(c.id, Math.max(Math.abs(c.margin ?? 1), 1e-9));
  const coords = coordsOf(specs, start);
  if (coords.length === 0) return null;

  let cur = clone(start);
  let vCur = violation(r0, scale);
  // moves: a whole parameter (every joint at once), then single entries
  const names = [...new Set(coords.map((c) => c.name))];
  const moves: Coord[][] = [...names.map((n) => coords.filter((c) => c.name === n)), ...coords.filter((c) => (start[c.name]?.length ?? 0) > 1).map((c) => [c])];
  for (let iter = 0; iter < 60 && vCur > 0 && evals < budget; iter++) {
    let best: { v: number; vals: ParamValues } | null = null;
    for (const factors of [[2, 0.5], [8, 0.125]]) {
      const cands: ParamValues[] = [];
      for (const mv of moves)
        for (const f of factors) {
          const vals = clone(cur);
          let moved = false;
          for (const c of mv) {
            const x = cur[c.name][c.index];
            const nx = within(c, x * f);
            if (nx !== x) moved = true;
            vals[c.name][c.index] = nx;
          }
          if (moved) cands.push(vals);
        }
      if (evals + cands.length > budget) break;
      const res = await Promise.all(cands.map((v) => ev(v)));
      res.forEach((r, i) => {
        const v = violation(r, scale);
        if (v < vCur - 1e-12 && (!best || v < best.v)) best = { v, vals: cands[i] };
      });
      if (best) break;
    }
    if (!best) return null;
    cur = (best as { v: number; vals: ParamValues }).vals;
    vCur = (best as { v: number; vals: ParamValues }).v;
  }
  if (vCur > 0) return null;

  // bisect each moved gain back toward where it started (log space), keeping all conditions
  for (const c of coords) {
    const x0 = start[c.name][c.index];
    let good = cur[c.name][c.index];
    if (good === x0) continue;
    // back to where it started, if the others suffice
    const back = clone(cur);
    back[c.name][c.index] = x0;
    if (violation(await ev(back), scale) === 0) {
      cur = back;
      continue;
    }
    let bad = x0;
    for (let k = 0; k < 8 && evals < budget; k++) {
      const mid = Math.sqrt(good * bad);
      const vals = clone(cur);
      vals[c.name][c.index] = mid;
      const r = await ev(vals);
      if (violation(r, scale) === 0) good = mid;
      else bad = mid;
    }
    cur[c.name][c.index] = good;
  }
  // tidy numbers: 3 significant digits, rounded away from the start, when that still holds
  const tidy = clone(cur);
  for (const c of coords) {
    const x0 = start[c.name][c.index];
    const x = cur[c.name][c.index];
    if (x === x0) continue;
    const p = Math.pow(10, Math.floor(Math.log10(Math.abs(x))) - 2);
    tidy[c.name][c.index] = within(c, (x > x0 ? Math.ceil(x / p) : Math.floor(x / p)) * p);
    tidy[c.name][c.index] = Number(tidy[c.name][c.index].toPrecision(3));
  }
  if (evals < budget + 1) {
    const r = await ev(tidy);
    if (violation(r, scale) === 0) cur = tidy;
  }
  const changed = Object.keys(cur).filter((k) => cur[k].some((x, i) => x !== start[k][i]));
  return { values: cur, changed, evaluations: evals };
}
