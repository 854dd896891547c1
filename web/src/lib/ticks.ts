// Axis ticks a person can read: "nice" steps (1, 2, 2.5, 5 × 10^k), at least three labelled
// ticks on any non-empty range, labels with the precision the step needs (no 1.4e-258 from
// rounding noise next to a tick at 0), and values formatted relative to the axis span.

/** The nice step nearest above span / target: 1, 2, 2.5 or 5 × 10^k. */
export function niceStep(span: number, target = 5): number {
  if (!(span > 0) || !Number.isFinite(span)) return 1;
  const raw = span / Math.max(1, target);
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  const f = raw / p;
  const m = f <= 1 ? 1 : f <= 2 ? 2 : f <= 2.5 ? 2.5 : f <= 5 ? 5 : 10;
  return m * p;
}

/**
 * Tick values inside [lo, hi]: multiples of a nice step, aiming for `target` intervals and
 * never fewer than three ticks (the step shrinks until three fit).
 */
export function niceTicks(lo: number, hi: number, target = 5): number[] {
  if (!Number.isFinite(lo) || !Number.isFinite(hi)) return [];
  if (hi < lo) [lo, hi] = [hi, lo];
  if (hi === lo) return [lo];
  let step = niceStep(hi - lo, target);
  for (let guard = 0; guard < 8; guard++) {
    const out: number[] = [];
    const first = Math.ceil(lo / step - 1e-9);
    const last = Math.floor(hi / step + 1e-9);
    for (let k = first; k <= last && out.length < 200; k++) out.push(snap(k * step, step));
    if (out.length >= 3) return out;
    step = niceStep(hi - lo, (target + 1) * 2 ** (guard + 1));
  }
  return [lo, (lo + hi) / 2, hi];
}

/** k·step with the floating-point noise of the product removed (0.30000000000000004 → 0.3). */
function snap(v: number, step: number): number {
  const d = decimalsFor(step);
  const r = Number(v.toFixed(Math.min(20, d)));
  return Math.abs(r) < step * 1e-9 ? 0 : r;
}

/** Decimals needed to write multiples of `step` exactly (0.25 → 2, 5 → 0). */
export function decimalsFor(step: number): number {
  if (!(step > 0) || !Number.isFinite(step)) return 0;
  let d = Math.max(0, -Math.floor(Math.log10(step)));
  while (d < 15 && Math.abs(Math.round(step * 10 ** d) - step * 10 ** d) > 1e-6 * step * 10 ** d) d++;
  return d;
}

/** Labels for ticks of one step: same decimals for all, exponents only for very large/small steps. */
export function tickLabels(ticks: number[], step?: number): string[] {
  if (ticks.length === 0) return [];
  const s = step ?? (ticks.length > 1 ? Math.abs(ticks[1] - ticks[0]) : Math.abs(ticks[0]) || 1);
  const big = Math.max(...ticks.map((t) => Math.abs(t)));
  if (big >= 1e6 || (s > 0 && s < 1e-4)) {
    const exp = Math.floor(Math.log10(big || s));
    const mantDec = Math.max(0, decimalsFor(s / 10 ** exp));
    return ticks.map((t) => (t === 0 ? '0' : `${(t / 10 ** exp).toFixed(Math.min(mantDec, 6))}e${exp}`));
  }
  const d = decimalsFor(s);
  return ticks.map((t) => {
    const v = Math.abs(t) < s * 1e-9 ? 0 : t;
    const txt = v.toFixed(Math.min(d, 10));
    return txt === '-0' || /^-0\.0*$/.test(txt) ? txt.slice(1) : txt;
  });
}

/**
 * A value read out next to an axis spanning `span` (legend, cursor): 4 significant digits of
 * the span's scale; values below span·1e-6 print as 0 so noise never shows as 1.4e-258.
 */
export function fmtValue(v: number | null | undefined, span: number): string {
  if (v === null || v === undefined || Number.isNaN(v)) return '—';
  if (!Number.isFinite(v)) return v > 0 ? '∞' : '−∞';
  const sc = Number.isFinite(span) && span > 0 ? span : Math.abs(v) || 1;
  if (Math.abs(v) < sc * 1e-6) return '0';
  const a = Math.abs(v);
  if (a >= 1e6 || a < 1e-4) return v.toExponential(3).replace('e+', 'e');
  const d = Math.max(0, Math.min(8, 3 - Math.floor(Math.log10(sc))));
  return String(Number(v.toFixed(d)));
}

/** A padded y range for data in [lo, hi]; flat or empty data get a sensible span. */
export function paddedRange(lo: number, hi: number): [number, number] {
  if (!Number.isFinite(lo) || !Number.isFinite(hi)) return [-1, 1];
  if (hi - lo < 1e-12 * Math.max(1, Math.abs(hi))) {
    // flat data: a span that reads as "constant" (±1 around 0, ±10 % elsewhere)
    const pad = hi === 0 && lo === 0 ? 1 : Math.max(Math.abs(hi) * 0.1, 1e-9);
    return [lo - pad, hi + pad];
  }
  const pad = (hi - lo) * 0.06;
  return [lo - pad, hi + pad];
}
