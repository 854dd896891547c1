import { describe, expect, it } from 'vitest';
import { defaultPlots as runPlotDefs, jointCount } from './plotdefs';
import { compareBuffer } from './compare';
import { fmtNum } from './format';
import type { Channel } from './types';

const ch = (name: string, group: string, unit = 'rad', description = ''): Channel => ({ name, unit, group, joint: null, description });

describe('plot layout from channels', () => {
  const chans: Channel[] = [ch('t', 'time', 's'), ch('q1', 'q'), ch('qd1', 'qd'), ch('e1', 'e'), ch('tau1', 'tau', 'N·m'), ch('q2', 'q'), ch('qd2', 'qd'), ch('e2', 'e'), ch('tau2', 'tau', 'N·m'), ch('s1', 'signal', 'rad/s', 'sliding variable, joint 1'), ch('s2', 'signal', 'rad/s', 'sliding variable, joint 2'), ch('khat1', 'signal', 'N·m'), ch('q_true1', 'q_true'), ch('dq1', 'dq')];
  it('has q vs q_d, e and τ per joint, then one plot per internal signal family', () => {
    const defs = runPlotDefs(chans, ['shoulder', 'elbow']);
    expect(defs.map((d) => d.id)).toEqual(['q1', 'e1', 'tau1', 'q2', 'e2', 'tau2', 'sig-s', 'sig-khat1']);
    expect(defs[0].series.map((s) => s.channel)).toEqual(['qd1', 'q1']);
    expect(defs[0].title).toContain('shoulder');
    expect(defs[2].unit).toBe('N·m');
    expect(defs[6].series.map((s) => s.channel)).toEqual(['s1', 's2']);
    expect(defs[6].title).toContain('sliding variable');
  });
  it('groups per-joint copies of a signal by description and keeps distinct signals apart', () => {
    const sig = (name: string, description: string, unit = 'rad') => ch(name, 'signal', unit, description);
    const defs = runPlotDefs([ch('t', 'time', 's'), ch('q1', 'q'), sig('z1', 'regulatory variable z1'), sig('z2', 'z2 = ż1 + c z1', 'rad/s'), sig('s1_1', 'first surface s1, joint 1'), sig('s1_2', 'first surface s1, joint 2'), sig('eta2', 'η2 before regularisation', '')]);
    const sigs = defs.filter((d) => d.id.startsWith('sig-'));
    expect(sigs.map((d) => d.id)).toEqual(['sig-z1', 'sig-z2', 'sig-s1', 'sig-eta2']);
    expect(sigs[2].series.map((x) => x.channel)).toEqual(['s1_1', 's1_2']);
    expect(sigs[2].title).toBe('internal · s1 — first surface s1');
  });

  it('works from bare channel names (stored series)', () => {
    const defs = runPlotDefs(['t', 'q1', 'qd1', 'e1', 'tau1', 's1', 'dq1'], undefined);
    expect(defs.map((d) => d.id)).toEqual(['q1', 'e1', 'tau1', 'sig-s1']);
    expect(jointCount(['t', 'q1', 'q2', 'q3'])).toBe(3);
  });
});

describe('comparison buffer', () => {
  it('flattens the per-run series under "<id>:<channel>" with null → NaN', () => {
    const b = compareBuffer({ runs: [{ id: 3 } as never, { id: 4 } as never], series: { t: [0, 1], '3': { q1: [1, 2] }, '4': { q1: [3, null as unknown as number] } } as never });
    expect(b.channels).toEqual(['t', '3:q1', '4:q1']);
    expect(Array.from(b.column('3:q1'))).toEqual([1, 2]);
    expect(Number.isNaN(b.column('4:q1')[1])).toBe(true);
  });
});

describe('number formatting', () => {
  it('is compact', () => {
    expect(fmtNum(null)).toBe('—');
    expect(fmtNum(0)).toBe('0');
    expect(fmtNum(1.23456)).toBe('1.235');
    expect(fmtNum(0.0001234)).toBe('1.23e-4');
    expect(fmtNum(123456)).toBe('1.23e5');
    expect(fmtNum(Infinity)).toBe('∞');
  });
});

import { applyChoice, channelInfos, defaultPlots, emptyChoice, phasePortrait, slidingSlope, taskPath } from './plotdefs';
import { statusTone } from './status';

describe('plots users choose (new capability), generic over channel groups', () => {
  const chans: Channel[] = [ch('t', 'time', 's'), ch('q1', 'q'), ch('qd1', 'q_d'), ch('e1', 'e'), ch('tau1', 'tau', 'N·m'), ch('q2', 'q'), ch('qd2', 'q_d'), ch('e2', 'e'), ch('tau2', 'tau', 'N·m'), ch('x1', 'task', 'm'), ch('x3', 'task', 'm'), ch('Fe', 'force', 'N', 'contact force'), ch('dq1', 'dq'), ch('dqd1', 'dq_d')];
  it('gives an unknown channel group its own plot without a special case', () => {
    const ids = defaultPlots(chans).map((d) => d.id);
    expect(ids).toContain('g-task');
    expect(ids).toContain('g-force');
    expect(ids).not.toContain('g-dq');
  });
  it('overlays the joints: one plot per quantity', () => {
    const d = defaultPlots(chans, undefined, true);
    expect(d.slice(0, 3).map((x) => x.id)).toEqual(['q', 'e', 'tau']);
    expect(d[1].series.map((s) => s.channel)).toEqual(['e1', 'e2']);
  });
  it('removes plots and signals, adds signals, custom and XY plots', () => {
    const defs = defaultPlots(chans);
    const infos = channelInfos(chans);
    const c = { ...emptyChoice(), hidden: ['tau2'], removed: { q1: ['qd1'] }, added: { e1: ['dq1'] }, custom: [{ id: 'c1', channels: ['Fe'] }], xy: [{ id: 'phase1', x: 'e1', y: 'dq1-dqd1' }] };
    const shown = applyChoice(defs, c, infos, (x, y, id) => phasePortrait(1, infos.map((i) => i.name), 10, undefined) ?? { kind: 'xy', id, title: '', x: { channel: x, label: x, unit: '' }, y: { channel: y, label: y, unit: '' }, guides: [] });
    expect(shown.some((d) => d.id === 'tau2')).toBe(false);
    const q1 = shown.find((d) => d.id === 'q1')!;
    expect(q1.kind === 'time' && q1.series.map((s) => s.channel)).toEqual(['q1']);
    const e1 = shown.find((d) => d.id === 'e1')!;
    expect(e1.kind === 'time' && e1.series.map((s) => s.channel)).toEqual(['e1', 'dq1']);
    expect(shown.some((d) => d.id === 'c1')).toBe(true);
    const ph = shown.find((d) => d.id === 'phase1')!;
    expect(ph.kind).toBe('xy');
    if (ph.kind === 'xy') expect(ph.guides).toEqual([{ type: 'line', slope: -10, intercept: 0, label: 's = 0' }]);
  });
  it('reads the sliding line s = ė + Λe from the controller’s parameters', () => {
    const params = [{ name: 'lambda', description: 'slope of the sliding surface s = ė + Λe' }];
    expect(slidingSlope(params, { lambda: [5, 7] }, 2)).toBe(7);
    expect(slidingSlope([{ name: 'c1', description: 'gain' }], { c1: [1] }, 1)).toBeNull();
  });
  it('offers the task-space path when the run has task-space channels', () => {
    expect(taskPath(channelInfos(chans))?.x.channel).toBe('x1');
    expect(taskPath(channelInfos(chans.slice(0, 9)))).toBeNull();
  });
  it('gives every status a tone, new ones included', () => {
    expect(statusTone('completed')).toBe('ok');
    expect(statusTone('estopped')).toBe('bad');
    expect(statusTone('degraded')).toBe('warn');
    expect(statusTone('something_new')).toBe('warn');
  });
});
