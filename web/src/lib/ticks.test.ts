import { describe, expect, it } from 'vitest';
import { decimalsFor, fmtValue, niceStep, niceTicks, tickLabels } from './ticks';

describe('nice ticks (finding 9)', () => {
  it('gives a torque axis up to 3,872 N·m more than a lone 0 tick', () => {
    const t = niceTicks(-250, 3872);
    expect(t.length).toBeGreaterThanOrEqual(3);
    const labels = tickLabels(t);
    expect(labels.filter((l) => l !== '0').length).toBeGreaterThanOrEqual(2);
    expect(t).toContain(0);
    for (const v of t) expect(v % 500).toBe(0);
  });
  it('uses steps of 1, 2, 2.5 or 5 × 10^k', () => {
    for (const span of [0.0037, 0.9, 7, 130, 3872, 1e6]) {
      const s = niceStep(span);
      const m = s / Math.pow(10, Math.floor(Math.log10(s)));
      expect([1, 2, 2.5, 5, 10].some((x) => Math.abs(x - m) < 1e-9)).toBe(true);
    }
  });
  it('has at least three ticks even on a tiny range away from zero', () => {
    const t = niceTicks(0.99981, 1.00019);
    expect(t.length).toBeGreaterThanOrEqual(3);
    expect(new Set(tickLabels(t)).size).toBe(t.length);
  });
  it('labels with one precision and no float noise', () => {
    expect(tickLabels(niceTicks(0, 1))).toEqual(['0.0', '0.2', '0.4', '0.6', '0.8', '1.0']);
    expect(tickLabels([-0.5, -0.25, 0, 0.25])).toEqual(['-0.50', '-0.25', '0.00', '0.25']);
    expect(decimalsFor(0.25)).toBe(2);
    expect(decimalsFor(500)).toBe(0);
  });
  it('writes huge or tiny steps with an exponent', () => {
    expect(tickLabels([0, 2e6, 4e6])).toEqual(['0', '2e6', '4e6']);
    expect(tickLabels([0, 2e-5, 4e-5])[1]).toMatch(/e-5$/);
  });
});

describe('read-out values (finding 9)', () => {
  it('never shows 1.4e-258 for a value that is zero at the axis scale', () => {
    expect(fmtValue(1.4e-258, 2)).toBe('0');
    expect(fmtValue(-3e-9, 10)).toBe('0');
  });
  it('keeps four significant digits of the span', () => {
    expect(fmtValue(3871.56, 4000)).toBe('3872');
    expect(fmtValue(0.123456, 1)).toBe('0.123');
    expect(fmtValue(null, 1)).toBe('—');
  });
});
