import { describe, expect, it } from 'vitest';
import { nearestSatisfying, type Evaluate } from './nearest';
import { FormState, parseField } from './formstate';
import { runAgainNote, runAgainRequest, simBesideRequest } from './runagain';
import type { ParamSpec, RunDetail } from './types';

const spec = (name: string, o: Partial<ParamSpec> = {}): ParamSpec => ({ name, symbol: name, unit: '', shape: 'per_joint', default: 1, min: 0, max: 1e6, min_exclusive: true, tunable: true, description: '', equation: '', ...o });

// two sufficient conditions like (2.29)/(2.30): k > 2 c (per joint) and W > 50
const fake: Evaluate = async (v) => {
  const conditions = v.k.map((k, i) => ({ id: `k${i}`, equation: '(2.29)', statement: 'k > 2c', holds: k > 2 * v.c[i], margin: k - 2 * v.c[i], detail: '' }));
  conditions.push({ id: 'w', equation: '(2.30)', statement: 'W > 50', holds: v.W[0] > 50, margin: v.W[0] - 50, detail: '' });
  return { conditions, all_hold: conditions.every((c) => c.holds) };
};

describe('nearest gains that satisfy the conditions (finding 5)', () => {
  const specs = [spec('k'), spec('c'), spec('W', { shape: 'scalar' }), spec('n', { description: 'a whole number of steps' }), spec('fbar', { shape: 'scalar', description: 'analysis only: bound on the disturbance' })];
  it('finds gains close to the start that make every condition hold', async () => {
    const start = { k: [10, 3], c: [25, 1], W: [20], n: [3], fbar: [23] };
    const r = await nearestSatisfying(specs, start, fake);
    expect(r).not.toBeNull();
    const ok = await fake(r!.values);
    expect(ok.all_hold).toBe(true);
    // only the gains that needed to move did; joint 2 already held
    expect(r!.values.k[1]).toBe(3);
    expect(r!.values.c[1]).toBe(1);
    expect(r!.values.n).toEqual([3]);
    expect(r!.values.fbar).toEqual([23]);
    expect(r!.changed.sort()).toEqual(expect.arrayContaining(['W']));
    // close: within a factor 2.2 of the boundary per moved gain
    expect(r!.values.W[0]).toBeLessThan(110);
    expect(r!.evaluations).toBeLessThan(400);
  });
  it('says nothing when the gains already hold', async () => {
    expect(await nearestSatisfying(specs, { k: [10, 10], c: [1, 1], W: [60], n: [1], fbar: [1] }, fake)).toBeNull();
  });
});

describe('what is on screen is what runs (finding 1)', () => {
  const k = spec('k', { min: 0, min_exclusive: false });
  it('names the box and says what is allowed', () => {
    expect(parseField(k, '-5', 'k (joint 1)')).toEqual({ error: 'k (joint 1) must be at least 0.' });
    const letters = parseField(k, 'abc', 'k (joint 1)');
    expect('error' in letters && letters.error).toMatch(/“abc” is not a number \(for example/);
    expect('error' in parseField(k, '', 'k (joint 1)') && 'empty').toBe('empty');
    expect(parseField(k, '2.5', 'k (joint 1)')).toEqual({ value: 2.5 });
  });
  it('a box in error blocks Start with the reason until it is fixed', () => {
    const f = new FormState();
    f.set('k', 0, 'k (joint 1)', 'k (joint 1) must be at least 0.');
    expect(f.valid).toBe(false);
    expect(f.blockReason()).toContain('k (joint 1)');
    f.set('k', 0, 'k (joint 1)', null);
    expect(f.valid).toBe(true);
    expect(f.blockReason()).toBeNull();
  });
});

describe('run again (finding 8)', () => {
  it('repeats gains, duration, mode, speed, seed and backend of the stored run', () => {
    const d = { id: 3, scenario: 'ch2-regulation', controller: 'smc', params: { k: [3, 4] }, duration: 2.5, mode: 'fast', speed: 1, seed: 7, backend: 'sim' } as unknown as RunDetail;
    expect(runAgainRequest(d)).toEqual({ scenario: 'ch2-regulation', controller: 'smc', params: { k: [3, 4] }, duration: 2.5, mode: 'fast', seed: 7 });
    const hw = runAgainRequest({ ...d, mode: 'realtime', speed: 2, backend: 'hardware' } as RunDetail);
    expect(hw).toMatchObject({ mode: 'realtime', speed: 1, backend: 'hardware', seed: 7 });
  });
  it('repeats the preset entry and the nominal-model flag (round 2: stored with the run)', () => {
    const d = { id: 4, scenario: 'ch3-impedance', controller: 'absmc_impedance', variant: 'constant_c2', ideal: true, params: { c1: [1, 1, 1] }, duration: 2, mode: 'fast', speed: 1, seed: 1, backend: 'sim', events: [{ t: 0.5, name: 'c1', old: [1, 1, 1], new: [2, 2, 2] }] } as unknown as RunDetail;
    expect(runAgainRequest(d)).toMatchObject({ variant: 'constant_c2', ideal: true, params: { c1: [1, 1, 1] } });
    expect(runAgainNote({ ...d, events: [] })).toBeNull();
  });
  it('repeats the gain changes made during the run at their times, not its plant or safety events', () => {
    const d = { id: 5, scenario: 'ch2-regulation', controller: 'smc', params: { k: [3, 4] }, duration: 5, mode: 'realtime', speed: 1, seed: 1, backend: 'sim',
      events: [{ t: 0.2, kind: 'gain', name: 'k', old: [3, 4], new: [6, 6] }, { t: 1, kind: 'plant', name: 'mass_change', type: 'mass_change' },
        { t: 1.5, name: 'W', old: [100, 100], new: [50, 50] }, { t: 2, kind: 'safety', name: 'saturation', type: 'saturation' }] } as unknown as RunDetail;
    expect(runAgainRequest(d).gain_changes).toEqual([{ t: 0.2, name: 'k', value: [6, 6] }, { t: 1.5, name: 'W', value: [50, 50] }]);
    expect(runAgainNote(d)).toBe('Run again repeats the 2 gain changes made during this run at the same times.');
    expect(runAgainRequest({ ...d, events: [] }).gain_changes).toBeUndefined();
  });
});

describe('sim beside real (new capability)', () => {
  it('runs a hardware run\'s experiment in simulation with the same gains, duration and seed', () => {
    const d = { id: 9, scenario: 'ch5-cool-absmc', controller: 'absmc_pid', params: { c1: [1, 2, 3] }, duration: 20, mode: 'realtime', speed: 1, seed: 4, backend: 'hardware' } as unknown as RunDetail;
    expect(simBesideRequest(d)).toEqual({ scenario: 'ch5-cool-absmc', controller: 'absmc_pid', params: { c1: [1, 2, 3] }, duration: 20, mode: 'fast', seed: 4 });
  });
});
