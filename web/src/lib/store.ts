// Per-plot min–max decimation to the pixel width, incremental: the buckets of a fixed time
// window (the whole run while streaming) are kept between frames and only the rows that
// arrived since the last frame are folded in, so a 60 s 2 kHz run costs O(new rows) per frame
// instead of O(all rows) per plot. Runs in the data worker; pure, so it is unit-tested here.
import { lowerBound, SampleBuffer } from './samples';

export interface PlotRequest {
  key: string;
  /** channel names; "a-b" is the difference of two channels (e.g. ė = dq1-dqd1) */
  channels: string[];
  /** pixel width: the number of buckets */
  buckets: number;
}

export interface XYRequest {
  key: string;
  x: string;
  y: string;
  maxPoints: number;
}

export interface PlotData {
  key: string;
  x: Float64Array;
  ys: Float64Array[];
  /** min and max of the drawn values inside the window (NaN when none) */
  lo: number;
  hi: number;
}

export interface XYData {
  key: string;
  x: Float64Array;
  y: Float64Array;
  lo: [number, number];
  hi: [number, number];
}

type Getter = ((i: number) => number) | null;

/** Value of channel `name` at row i: a column, or the difference "a-b" of two. */
export function getter(buf: SampleBuffer, name: string): Getter {
  const k = buf.index(name);
  if (k >= 0) {
    const col = buf.column(k);
    return (i) => col[i];
  }
  const m = /^(.+?)-(.+)$/.exec(name);
  if (m) {
    const a = buf.index(m[1]);
    const b = buf.index(m[2]);
    if (a >= 0 && b >= 0) {
      const ca = buf.column(a);
      const cb = buf.column(b);
      return (i) => ca[i] - cb[i];
    }
  }
  return null;
}

interface ChannelBuckets {
  mn: Float64Array;
  mx: Float64Array;
  imn: Int32Array;
  imx: Int32Array;
}

/** Buckets of one window [a, b] split into n equal time slices. */
class BucketCache {
  readonly first: Int32Array;
  readonly last: Int32Array;
  readonly chans = new Map<string, ChannelBuckets>();
  /** rows [start, next) are folded in */
  start = -1;
  next = -1;
  usedAt = 0;
  constructor(
    readonly a: number,
    readonly b: number,
    readonly n: number,
    readonly dropped: number,
  ) {
    this.first = new Int32Array(n).fill(-1);
    this.last = new Int32Array(n).fill(-1);
  }
  bucketOf(t: number): number {
    const k = Math.floor(((t - this.a) / (this.b - this.a)) * this.n);
    return k < 0 ? 0 : k >= this.n ? this.n - 1 : k;
  }
}

function newChannel(n: number): ChannelBuckets {
  return { mn: new Float64Array(n).fill(Infinity), mx: new Float64Array(n).fill(-Infinity), imn: new Int32Array(n).fill(-1), imx: new Int32Array(n).fill(-1) };
}

function fold(ch: ChannelBuckets, k: number, v: number, i: number): void {
  if (v !== v) return;
  if (v < ch.mn[k]) {
    ch.mn[k] = v;
    ch.imn[k] = i;
  }
  if (v > ch.mx[k]) {
    ch.mx[k] = v;
    ch.imx[k] = i;
  }
}

export class DecimationStore {
  buf: SampleBuffer | null = null;
  private caches = new Map<string, BucketCache>();
  private clock = 0;

  setBuffer(buf: SampleBuffer | null): void {
    this.buf = buf;
    this.caches.clear();
  }

  /** [t0, tLast] of the data, or null when empty. */
  extent(): [number, number] | null {
    const b = this.buf;
    if (!b || b.length === 0) return null;
    const t = b.column(0);
    return [t[0], t[t.length - 1]];
  }

  private cacheFor(a: number, b: number, n: number): BucketCache {
    const buf = this.buf!;
    const key = `${a}|${b}|${n}`;
    let c = this.caches.get(key);
    if (c && c.dropped !== buf.dropped) c = undefined;
    if (!c) {
      c = new BucketCache(a, b, n, buf.dropped);
      this.caches.set(key, c);
    }
    c.usedAt = this.clock;
    return c;
  }

  /** Folds the rows that arrived since the last call into the cache (all its channels). */
  private advance(c: BucketCache, gets: Map<string, Getter>): void {
    const buf = this.buf!;
    const t = buf.column(0);
    const n = t.length;
    if (c.start < 0) {
      c.start = lowerBound(t, c.a, n);
      c.next = c.start;
    }
    // new channels: fold the rows already covered
    for (const [name, g] of gets) {
      if (c.chans.has(name)) continue;
      const ch = newChannel(c.n);
      if (g) for (let i = c.start; i < c.next; i++) fold(ch, c.bucketOf(t[i]), g(i), i);
      c.chans.set(name, ch);
    }
    let i = c.next;
    const getters = [...c.chans.keys()].map((name) => [c.chans.get(name)!, gets.get(name) ?? getter(buf, name)] as const);
    for (; i < n; i++) {
      const ti = t[i];
      if (ti > c.b) break;
      const k = c.bucketOf(ti);
      if (c.first[k] < 0) c.first[k] = i;
      c.last[k] = i;
      for (const [ch, g] of getters) if (g) fold(ch, k, g(i), i);
    }
    c.next = i;
  }

  /** Decimated rows of one plot for the window [a, b]. */
  plot(req: PlotRequest, a: number, b: number): PlotData {
    const buf = this.buf;
    const empty = (): PlotData => ({ key: req.key, x: new Float64Array(0), ys: req.channels.map(() => new Float64Array(0)), lo: NaN, hi: NaN });
    if (!buf || buf.length === 0 || !(b > a)) return empty();
    const t = buf.column(0);
    const n = t.length;
    const gets = new Map(req.channels.map((c) => [c, getter(buf, c)] as const));
    const nb = Math.max(1, Math.floor(req.buckets));
    let i0 = lowerBound(t, a, n);
    let i1 = lowerBound(t, b, n);
    while (i1 < n && t[i1] <= b) i1++;
    const before = i0 > 0 ? i0 - 1 : -1;
    const after = i1 < n ? i1 : -1;
    let lo = Infinity;
    let hi = -Infinity;
    const within = (ti: number, v: number) => {
      if (ti >= a && ti <= b && v === v) {
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      }
    };
    if (i1 - i0 <= 2 * nb) {
      if (before >= 0) i0 = before;
      if (after >= 0) i1 = after + 1;
      const m = i1 - i0;
      const x = new Float64Array(m);
      for (let i = 0; i < m; i++) x[i] = t[i0 + i];
      const ys = req.channels.map((c) => {
        const g = gets.get(c);
        const y = new Float64Array(m);
        for (let i = 0; i < m; i++) {
          const v = g ? g(i0 + i) : NaN;
          y[i] = v;
          within(x[i], v);
        }
        return y;
      });
      return { key: req.key, x, ys, lo, hi };
    }
    this.clock++;
    const c = this.cacheFor(a, b, nb);
    this.advance(c, gets);
    const cap = 2 * nb + 2;
    const x = new Float64Array(cap);
    const ys = req.channels.map(() => new Float64Array(cap));
    const chans = req.channels.map((name) => c.chans.get(name)!);
    let out = 0;
    const push = (row: number) => {
      x[out] = t[row];
      req.channels.forEach((name, k) => {
        const g = gets.get(name);
        ys[k][out] = g ? g(row) : NaN;
      });
      out++;
    };
    if (before >= 0) push(before);
    for (let k = 0; k < nb; k++) {
      const f = c.first[k];
      if (f < 0) continue;
      const l = c.last[k];
      x[out] = t[f];
      x[out + 1] = t[l];
      chans.forEach((ch, s) => {
        const y = ys[s];
        if (ch.imn[k] < 0) {
          y[out] = NaN;
          y[out + 1] = NaN;
        } else if (ch.imn[k] <= ch.imx[k]) {
          y[out] = ch.mn[k];
          y[out + 1] = ch.mx[k];
        } else {
          y[out] = ch.mx[k];
          y[out + 1] = ch.mn[k];
        }
        within(t[f], ch.mn[k]);
        within(t[f], ch.mx[k]);
      });
      out += 2;
    }
    if (after >= 0 && c.next >= after) push(after);
    return { key: req.key, x: x.subarray(0, out), ys: ys.map((y) => y.subarray(0, out)), lo, hi };
  }

  /** Points of an XY plot (y against x) over the time window, thinned by stride to maxPoints. */
  xy(req: XYRequest, a: number, b: number): XYData {
    const buf = this.buf;
    const out: XYData = { key: req.key, x: new Float64Array(0), y: new Float64Array(0), lo: [NaN, NaN], hi: [NaN, NaN] };
    if (!buf || buf.length === 0) return out;
    const gx = getter(buf, req.x);
    const gy = getter(buf, req.y);
    if (!gx || !gy) return out;
    const t = buf.column(0);
    const n = t.length;
    const i0 = lowerBound(t, a, n);
    let i1 = lowerBound(t, b, n);
    while (i1 < n && t[i1] <= b) i1++;
    const m = i1 - i0;
    if (m <= 0) return out;
    const stride = Math.max(1, Math.ceil(m / Math.max(2, req.maxPoints)));
    const cnt = Math.ceil(m / stride) + 1;
    const x = new Float64Array(cnt);
    const y = new Float64Array(cnt);
    let j = 0;
    let lx = Infinity;
    let hx = -Infinity;
    let ly = Infinity;
    let hy = -Infinity;
    const take = (i: number) => {
      const vx = gx(i);
      const vy = gy(i);
      x[j] = vx;
      y[j] = vy;
      j++;
      if (vx === vx) {
        lx = Math.min(lx, vx);
        hx = Math.max(hx, vx);
      }
      if (vy === vy) {
        ly = Math.min(ly, vy);
        hy = Math.max(hy, vy);
      }
    };
    for (let i = i0; i < i1; i += stride) take(i);
    if ((i1 - 1 - i0) % stride !== 0) take(i1 - 1);
    out.x = x.subarray(0, j);
    out.y = y.subarray(0, j);
    out.lo = [lx, ly];
    out.hi = [hx, hy];
    return out;
  }

  /** Values of `channels` at time t (the last sample at or before it), or the latest sample when t is null. */
  valuesAt(channels: string[], t: number | null): { t: number; values: number[] } | null {
    const buf = this.buf;
    if (!buf || buf.length === 0) return null;
    const tc = buf.column(0);
    let i = tc.length - 1;
    if (t !== null) {
      i = lowerBound(tc, t, tc.length);
      if (i >= tc.length || tc[i] > t) i--;
      if (i < 0) i = 0;
    }
    return { t: tc[i], values: channels.map((c) => getter(buf, c)?.(i) ?? NaN) };
  }

  /** Drops caches not used by the last `keep` requests. */
  prune(keep = 4): void {
    for (const [k, c] of this.caches) if (this.clock - c.usedAt > keep) this.caches.delete(k);
  }
}
