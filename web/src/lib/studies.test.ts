import { describe, expect, it } from 'vitest';
import { bestRun, deleteBlocked, gainAxes, heatMap, histogram, measures, objectiveLabel, paretoFront, percent, pointRuns, shares, type StudyRun } from './studies';

function run(i: number, over: Partial<StudyRun> = {}): StudyRun {
  return {
    index: i,
    point: Math.floor(i / 2),
    plant: i % 2,
    seed: 1,
    params: { k: 2 + Math.floor(i / 2), W: 50 },
    plant_values: { m2: 1 + 0.1 * (i % 2) },
    status: 'completed',
    t_end: 1,
    steps: 1000,
    cause: '',
    conditions_hold: true,
    feasible: true,
    violations: [],
    objective: 10 - i,
    objectives: [10 - i],
    metrics: { rmse: [0.1 * i, 0.2 * i], tv: [1, null] },
    run_id: null,
    ...over,
  };
}

describe('study measures', () => {
  it('offers the objective, its terms and each metric per joint and over joints', () => {
    const ms = measures([run(1)], { id: 's', scenario: 'x', controller: 'smc', objectives: [{ metric: 'rmse', joint: 'max' }] });
    const keys = ms.map((m) => m.key);
    expect(keys.slice(0, 2)).toEqual(['objective', 'obj:0']);
    expect(keys).toContain('m:rmse:max');
    expect(keys).toContain('m:rmse:1');
    const r = run(3);
    expect(ms.find((m) => m.key === 'm:rmse:max')!.value(r)).toBeCloseTo(0.6);
    expect(ms.find((m) => m.key === 'm:rmse:0')!.value(r)).toBeCloseTo(0.3);
    // a reduction over joints is undefined when one joint's value is
    expect(ms.find((m) => m.key === 'm:tv:max')!.value(r)).toBeNull();
  });
  it('offers the task axes when the runs have them', () => {
    const ms = measures([run(1, { axis_metrics: { rmse: [1, 2, 3] } })]);
    const axis = ms.find((m) => m.key === 'a:rmse:2')!;
    expect(axis.label).toBe('rmse axis z');
    expect(axis.value(run(1, { axis_metrics: { rmse: [1, 2, 3] } }))).toBe(3);
    expect(objectiveLabel({ metric: 'rmse', axis: 'max' })).toBe('rmse.axes.max');
    expect(objectiveLabel({ metric: 'rmse', axis: 'z' })).toBe('rmse.z');
    expect(objectiveLabel({ metric: 'tv', joint: 2 })).toBe('tv.2');
  });
});

describe('Pareto front', () => {
  it('keeps exactly the points nothing beats on both', () => {
    const pts = [
      { x: 1, y: 5 },
      { x: 2, y: 3 },
      { x: 3, y: 4 }, // beaten by (2, 3)
      { x: 4, y: 1 },
      { x: 5, y: 1 }, // beaten by (4, 1)
    ];
    expect(paretoFront(pts)).toEqual([0, 1, 3]);
    // brute-force oracle on random points
    let seed = 3;
    const rnd = () => ((seed = (seed * 16807) % 2147483647) / 2147483647);
    const many = Array.from({ length: 200 }, () => ({ x: rnd(), y: rnd() }));
    const oracle = many
      .map((p, i) => ({ p, i }))
      .filter(({ p }) => !many.some((q) => q.x <= p.x && q.y <= p.y && (q.x < p.x || q.y < p.y)))
      .map(({ i }) => i)
      .sort((a, b) => a - b);
    expect([...paretoFront(many)].sort((a, b) => a - b)).toEqual(oracle);
  });
});

describe('shares, heat map, histogram', () => {
  const runs = [run(0), run(1, { status: 'diverged', feasible: false }), run(2, { conditions_hold: false, feasible: false }), run(3)];
  it('counts diverged runs and failing conditions', () => {
    expect(shares(runs)).toEqual({ runs: 4, diverged: 1, conditionsFail: 1, infeasible: 2, notCompleted: 1 });
    expect(percent(1, 4)).toBe('25.0 %');
    expect(percent(0, 0)).toBe('—');
  });
  it('averages a measure over the plants of each gain point', () => {
    const obj = measures(runs)[0];
    const hm = heatMap(runs, 'k', 'W', obj);
    expect(hm.xs).toEqual([2, 3]);
    expect(hm.ys).toEqual([50]);
    expect(hm.binned).toBe(false);
    const c0 = hm.cells.find((c) => c.i === 0)!;
    expect(c0.mean).toBeCloseTo((10 + 9) / 2);
    expect(c0.runs).toBe(2);
    expect(c0.diverged).toBe(1);
    expect(hm.min).toBeCloseTo(7.5);
    expect(hm.max).toBeCloseTo(9.5);
    expect(gainAxes(runs)).toEqual(['W', 'k']);
  });
  it('bins continuous gains', () => {
    const many = Array.from({ length: 100 }, (_, i) => run(i, { params: { k: 1 + i * 0.37, W: 10 + i } }));
    const hm = heatMap(many, 'k', 'W', measures(many)[0], 8);
    expect(hm.binned).toBe(true);
    expect(hm.xs.length).toBe(8);
    expect(hm.cells.reduce((a, c) => a + c.runs, 0)).toBe(100);
  });
  it('bins a metric and counts the undefined values apart', () => {
    const h = histogram([1, 2, 2, 3, null, 4], 4);
    expect(h.values).toBe(5);
    expect(h.undefined).toBe(1);
    expect(h.counts.reduce((a, b) => a + b, 0)).toBe(5);
    expect(h.edges[0]).toBe(1);
    expect(h.edges[h.edges.length - 1]).toBe(4);
    expect(histogram([2, 2]).counts).toEqual([2]);
  });
  it('finds the best feasible run and the runs of its gain point', () => {
    expect(bestRun(runs)!.index).toBe(3);
    expect(pointRuns(runs, 1).map((r) => r.index)).toEqual([2, 3]);
  });
});

describe('deleting a study', () => {
  it('is blocked while it runs or waits, with the reason', () => {
    expect(deleteBlocked('running')).toBe('Cancel the study first');
    expect(deleteBlocked('queued')).toBe('Cancel the study first');
    for (const st of ['complete', 'interrupted', 'failed']) expect(deleteBlocked(st)).toBe('');
  });
});
