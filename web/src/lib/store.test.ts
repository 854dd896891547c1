import { describe, expect, it } from 'vitest';
import { minMaxDecimate } from './decimate';
import { SampleBuffer } from './samples';
import { DecimationStore } from './store';

function stream(n: number, chunk: number, f: (t: number) => number) {
  const buf = new SampleBuffer(['t', 'y', 'z'], 16);
  const store = new DecimationStore();
  store.setBuffer(buf);
  let row = 0;
  const push = (count: number) => {
    const t: number[] = [];
    const y: number[] = [];
    const z: number[] = [];
    for (let i = 0; i < count; i++, row++) {
      t.push(row * 0.0005);
      y.push(f(row * 0.0005));
      z.push(2);
    }
    buf.appendFrame({ first: row - count, count, stride: 1, data: [t, y, z] });
  };
  return { buf, store, push, n, chunk };
}

describe('incremental per-plot min–max decimation (finding 7)', () => {
  it('matches a full recomputation while the stream grows, spikes included', () => {
    const s = stream(120000, 34, (t) => Math.sin(7 * t) + (Math.abs(t - 31.4159) < 0.0003 ? 40 : 0));
    const a = 0;
    const b = 60;
    let last = null as ReturnType<DecimationStore['plot']> | null;
    for (let done = 0; done < s.n; done += 3400) {
      s.push(3400);
      last = s.store.plot({ key: 'p', channels: ['y', 'z'], buckets: 500 }, a, b);
    }
    expect(last!.x.length).toBeLessThanOrEqual(1002);
    expect(Math.max(...last!.ys[0])).toBeGreaterThanOrEqual(40);
    expect(last!.hi).toBeGreaterThanOrEqual(40);
    // same extrema per bucket as the one-shot decimation of the same window
    const t = s.buf.column('t');
    const full = minMaxDecimate(t, [s.buf.column('y')], a, b, 500);
    expect(Math.max(...full.ys[0])).toBeCloseTo(Math.max(...last!.ys[0]), 12);
    expect(Math.min(...full.ys[0])).toBeCloseTo(Math.min(...last!.ys[0]), 12);
  });
  it('returns the rows themselves for small windows, and differences of channels', () => {
    const s = stream(100, 100, (t) => t);
    s.push(100);
    const d = s.store.plot({ key: 'p', channels: ['y-z'], buckets: 500 }, 0, 1);
    expect(d.x.length).toBe(100);
    expect(d.ys[0][10]).toBeCloseTo(10 * 0.0005 - 2, 12);
  });
  it('thins XY plots by stride to at most maxPoints', () => {
    const s = stream(20000, 20000, (t) => Math.cos(t));
    s.push(20000);
    const xy = s.store.xy({ key: 'xy', x: 'y', y: 'z', maxPoints: 1000 }, 0, 100);
    expect(xy.x.length).toBeLessThanOrEqual(1001);
    expect(xy.x[xy.x.length - 1]).toBe(s.buf.last('y'));
  });
});

describe('probe for the arm view', () => {
  it('reads the sample at or before a time, or the latest', () => {
    const s = stream(100, 100, (t) => t * 10);
    s.push(100);
    expect(s.store.valuesAt(['y'], 0.0102)!.values[0]).toBeCloseTo(0.1, 12);
    expect(s.store.valuesAt(['y'], null)!.t).toBeCloseTo(99 * 0.0005, 12);
  });
});
