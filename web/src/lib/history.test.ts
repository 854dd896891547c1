import { describe, expect, it } from 'vitest';
import { gainsText, metricCell, metricNames, parseEntrySel, parseTags } from './history';
import type { HistoryRow } from './types';

const row = { id: 1, metrics: { rmse: [0.02, -0.05], tv: [10, null] }, joints: ['shoulder', 'elbow'], params: { k: [3, 4] } } as unknown as HistoryRow;

describe('history as a dashboard (new capability)', () => {
  it('shows the worst joint by default, one joint on request, all joints in the title', () => {
    expect(metricCell(row, 'rmse').value).toBe(-0.05);
    expect(metricCell(row, 'rmse', parseEntrySel('joint#1')).value).toBe(0.02);
    expect(metricCell(row, 'rmse').title).toBe('shoulder: 0.02, elbow: -0.05');
    expect(metricCell(row, 'nope').text).toBe('—');
  });
  it('lists metric columns and reads tags and gains', () => {
    expect(metricNames([row])).toEqual(['rmse', 'tv']);
    expect(parseTags(' tuned, week 3,tuned ,, ')).toEqual(['tuned', 'week 3']);
    expect(gainsText(row.params)).toBe('k 3, 4');
  });
  // issue 13 round 2: the worst over entries never mixes spaces or units
  const task = {
    id: 2,
    metrics: { u_max: [40, 50, 30, 5, 0, 26], rmse: [null, null, null, 0.003, 0.0001, 0.03] },
    joints: ['joint1', 'joint4', 'joint7'],
    entries: [
      ...['joint1', 'joint4', 'joint7'].map((name) => ({ name, space: 'joint', unit: 'rad', effort_unit: 'N·m' })),
      ...['x', 'y', 'z'].map((name) => ({ name, space: 'task', unit: 'm', effort_unit: 'N' })),
    ],
    params: {},
  } as unknown as HistoryRow;
  const cart = {
    id: 3,
    metrics: { u_max: [50, 0] },
    joints: ['y', 'theta'],
    entries: [{ name: 'y', space: 'joint', unit: 'm', effort_unit: 'N' }, { name: 'theta', space: 'joint', unit: 'rad', effort_unit: 'N·m' }],
    params: {},
  } as unknown as HistoryRow;
  it('takes the worst over one space and unit: torques of the joints, contact forces of the axes', () => {
    expect(metricCell(task, 'u_max').value).toBe(50);
    expect(metricCell(task, 'u_max').unit).toBe('N·m');
    expect(metricCell(task, 'u_max', parseEntrySel('task:m')).value).toBe(26);
    expect(metricCell(task, 'u_max', parseEntrySel('task:m')).unit).toBe('N');
    expect(metricCell(task, 'rmse', parseEntrySel('task:m')).value).toBe(0.03);
    expect(metricCell(task, 'rmse').text).toBe('—');
    expect(metricCell(task, 'u_max', parseEntrySel('task#3')).text).toBe('26 N');
    expect(metricCell(task, 'u_max').title).toContain('z: 26 N');
    expect(metricCell(task, 'u_max').title).toContain('joint1: 40 N·m');
  });
  it('never takes a cart force (N) for a joint torque (N·m)', () => {
    expect(metricCell(cart, 'u_max').value).toBe(0);
    expect(metricCell(cart, 'u_max', parseEntrySel('joint:m')).value).toBe(50);
    expect(metricCell(cart, 'u_max', parseEntrySel('joint:m')).unit).toBe('N');
    expect(metricCell(cart, 'u_max', parseEntrySel('task:m')).text).toBe('—');
  });
});
