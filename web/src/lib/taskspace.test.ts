// Task-space runs shown as such (issue 13, second round, with issue 17 #1): default plots of
// x against x_d, e_x and the contact force per axis; metric tables and comparisons that keep
// joints (rad, N·m) and task axes (m, N) apart; rise/settling markers on the task error plots;
// the (x, z) path with the preset's walls.
import { describe, expect, it } from 'vitest';
import { metricMarkers } from './markers';
import { comparisonRows, entryGroups, metricUnit } from './metrics';
import { defaultChoice, defaultPlots, runPlots, taskPath, wallGuides } from './plotdefs';
import type { Channel, JointMetrics, Wall } from './types';

const ch = (name: string, group: string, unit: string, joint: number | null = null): Channel => ({ name, unit, group, joint, description: '' });
// the channels of a ch3-impedance run (docs/scenarios.md): per joint q, τ; per axis x, x_d, e_x, F
const taskChannels: Channel[] = [
  ch('t', 'time', 's'),
  ...[1, 2, 3].flatMap((i) => [ch(`q${i}`, 'q', 'rad', i - 1), ch(`tau${i}`, 'tau', 'N·m', i - 1), ch(`dq${i}`, 'dq', 'rad/s', i - 1)]),
  ...[1, 2, 3].flatMap((i) => [ch(`x${i}`, 'x', 'm', i - 1), ch(`xd${i}`, 'x_d', 'm', i - 1), ch(`ex${i}`, 'e_x', 'm', i - 1), ch(`f${i}`, 'force', 'N', i - 1)]),
];
const walls: Wall[] = [
  { name: 'horizontal z = 0.33 m', normal: [0, 0, 1], point: [0, 0, 0.33], stiffness: 10000 },
  { name: 'vertical x = 0.15 m', normal: [-1, 0, 0], point: [0.15, 0, 0], stiffness: 2000 },
];
const jm = (name: string, space: string, unit: string, effort: string, m: Record<string, number | null>): JointMetrics => ({ name, space, unit, effort_unit: effort, metrics: m, reasons: {} });

describe('task-space plots', () => {
  it('shows per axis x vs x_d, e_x (m) and the contact force (N) first, then the joints q and τ', () => {
    const defs = defaultPlots(taskChannels, ['joint1', 'joint4', 'joint7'], false, ['x', 'y', 'z']);
    expect(defs.map((d) => d.id)).toEqual(['task-x1', 'task-ex1', 'task-f1', 'task-x2', 'task-ex2', 'task-f2', 'task-x3', 'task-ex3', 'task-f3', 'q1', 'tau1', 'q2', 'tau2', 'q3', 'tau3']);
    expect(defs[0].series.map((s) => s.channel)).toEqual(['xd1', 'x1']);
    expect(defs[0].unit).toBe('m');
    expect(defs[1].errorAxis).toBe(1);
    expect(defs[2].unit).toBe('N');
    expect(defs[8].title).toContain('z axis');
    expect(defs[8].title).toContain('contact force');
    // no q_d on a task run: the joint plot does not promise one
    expect(defs[9].title).not.toContain('q_d');
    // the task groups are not repeated as generic group plots
    expect(defs.some((d) => d.id.startsWith('g-'))).toBe(false);
  });
  it('overlays the axes into one plot per quantity and works from bare channel names', () => {
    const over = defaultPlots(taskChannels, undefined, true, ['x', 'y', 'z']);
    expect(over.slice(0, 3).map((d) => d.id)).toEqual(['task-x', 'task-ex', 'task-f']);
    expect(over[0].series).toHaveLength(6);
    expect(over.some((d) => d.series.length === 0)).toBe(false);
    const bare = defaultPlots(taskChannels.map((c) => c.name));
    expect(bare.slice(0, 3).map((d) => d.id)).toEqual(['task-x1', 'task-ex1', 'task-f1']);
  });
  it('marks rise and settling on the task error plots, by space', () => {
    const m = metricMarkers([jm('joint1', 'joint', 'rad', 'N·m', { rise_time: null }), jm('x', 'task', 'm', 'N', { rise_time: 0.4, settling_time: 1.2 })]);
    expect([...m.keys()]).toEqual(['task-ex1']);
    expect(m.get('task-ex1')?.map((x) => x.t)).toEqual([0.4, 1.2]);
  });
});

describe('the task-space path with the walls', () => {
  it('draws the walls of the preset where they are, the solid side marked', () => {
    const g = wallGuides(walls);
    expect(g).toEqual([
      { type: 'hline', y: 0.33, label: 'horizontal z = 0.33 m (10,000 N/m)', solid: 'below' },
      { type: 'vline', x: 0.15, label: 'vertical x = 0.15 m (2,000 N/m)', solid: 'right' },
    ]);
    // an inclined wall in the (x, z) plane is a line; a wall facing y does not cut the plane as one line
    const incl = wallGuides([{ name: 'w', normal: [-Math.SQRT1_2, 0, Math.SQRT1_2], point: [0.2, 0, 0.3], stiffness: 1 }, { name: 'y', normal: [0, 1, 0], point: [0, 0.1, 0], stiffness: 1 }]);
    expect(incl).toHaveLength(1);
    expect(incl[0].type).toBe('line');
    if (incl[0].type === 'line') {
      expect(incl[0].slope).toBeCloseTo(1);
      expect(incl[0].intercept).toBeCloseTo(0.1);
    }
  });
  it('is x against z with x_d against z_d, shown by default on a task run', () => {
    const infos = runPlots(taskChannels, [], defaultChoice(taskChannels), [], {}, { axes: ['x', 'y', 'z'], walls });
    const tp = infos.shown.find((d) => d.id === 'task-path');
    expect(tp?.kind).toBe('xy');
    if (tp?.kind === 'xy') {
      expect([tp.x.channel, tp.y.channel]).toEqual(['x1', 'x3']);
      expect(tp.ref).toEqual({ x: 'xd1', y: 'xd3', label: 'x_d, z_d' });
      expect(tp.guides).toHaveLength(2);
    }
    expect(taskPath([{ name: 'q1', unit: 'rad', group: 'q', description: '' }])).toBeNull();
    expect(defaultChoice(['t', 'q1', 'qd1', 'e1']).xy).toEqual([]);
  });
});

describe('metric tables with units', () => {
  const run = [jm('joint1', 'joint', 'rad', 'N·m', { rmse: null, u_max: 40 }), jm('joint4', 'joint', 'rad', 'N·m', { rmse: null, u_max: 20 }), jm('x', 'task', 'm', 'N', { rmse: 0.003, u_max: 5 }), jm('z', 'task', 'm', 'N', { rmse: 0.03, u_max: 26 })];
  it('groups the entries by space and units', () => {
    const g = entryGroups(run);
    expect(g.map((x) => [x.space, x.unit, x.effort, x.start, x.count])).toEqual([
      ['joint', 'rad', 'N·m', 0, 2],
      ['task', 'm', 'N', 2, 2],
    ]);
    expect(g[1].label).toContain('contact force in N');
    expect(entryGroups([{ name: 'q1', metrics: {}, reasons: {} }])[0].space).toBe('joint');
  });
  it('gives each metric its unit', () => {
    expect(metricUnit('rmse', 'm', 'N')).toBe('m');
    expect(metricUnit('u_max', 'm', 'N')).toBe('N');
    expect(metricUnit('tv', 'rad', 'N·m')).toBe('N·m');
    expect(metricUnit('settling_time', 'm', 'N')).toBe('s');
  });
  it('compares entries of one space and unit only: a cart y (m) is not a task axis y (m)', () => {
    const cart = [jm('y', 'joint', 'm', 'N', { u_max: 50 })];
    const task = [jm('y', 'task', 'm', 'N', { u_max: 3 })];
    const rows = comparisonRows([cart, task]);
    expect(rows.map((r) => [r.joint, r.values])).toEqual([
      ['y', [50, null]],
      ['y (task axis)', [null, 3]],
    ]);
    expect(rows[1].unit).toBe('N');
  });
});
