import { describe, expect, it } from 'vitest';
import { layoutTags, markerEvents, plantChanges } from './markers';

describe('event markers (findings 3 and 9)', () => {
  const plant = plantChanges({ changes: [{ t: 40, scale: { m1: 1.5, m2: 1.5 }, description: '150%' }] });
  it('numbers gain, plant and safety events in time order', () => {
    const m = markerEvents(
      [
        { t: 41, name: 'k', old: [3, 4], new: [10, 4] },
        { t: 12, name: 'torque_limit', kind: 'safety', joint: 2, value: 3.2, limit: 3 } as never,
      ],
      plant,
    );
    expect(m.map((x) => [x.n, x.kind, x.t])).toEqual([
      [1, 'safety', 12],
      [2, 'plant', 40],
      [3, 'gain', 41],
    ]);
    expect(m[1].text).toBe('m1 ×1.5, m2 ×1.5');
    expect(m[2].text).toBe('k: 3, 4 → 10, 4');
    expect(m[0].text).toContain('joint 2');
  });
  it('says which gain changes were scheduled (Run again repeating a run)', () => {
    const m = markerEvents([{ t: 1, kind: 'gain', name: 'k', old: [3, 4], new: [6, 4], scheduled: true } as never, { t: 2, name: 'k', old: [6, 4], new: [7, 4] }], []);
    expect(m.map((x) => x.text)).toEqual(['k: 3, 4 → 6, 4 (scheduled)', 'k: 6, 4 → 7, 4']);
  });
  it('leaves out plant changes beyond the run', () => {
    expect(markerEvents([], plant, 20)).toEqual([]);
  });
  it('never overprints: 16 markers 1 px apart stack, then collapse into a range tag', () => {
    const items = Array.from({ length: 16 }, (_, i) => ({ x: 100 + i, n: i + 1, kind: 'gain' }));
    const tags = layoutTags(items, 3, (l) => 7 * l.length + 6);
    // every member is represented exactly once
    expect(tags.flatMap((t) => t.members).sort((a, b) => a - b)).toEqual(items.map((i) => i.n));
    // no two tags in one row overlap
    for (const a of tags)
      for (const b of tags)
        if (a !== b && a.row === b.row) expect(a.x + 7 * a.label.length + 6 <= b.x || b.x + 7 * b.label.length + 6 <= a.x).toBe(true);
    expect(tags.length).toBeLessThanOrEqual(3);
    expect(tags.some((t) => /–/.test(t.label))).toBe(true);
  });
  it('keeps far-apart markers on the first row', () => {
    const tags = layoutTags([{ x: 10, n: 1, kind: 'gain' }, { x: 200, n: 2, kind: 'plant' }], 3, () => 12);
    expect(tags.map((t) => t.row)).toEqual([0, 0]);
  });
});
