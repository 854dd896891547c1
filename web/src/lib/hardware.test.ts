import { describe, expect, it } from 'vitest';
import { armStateText, backendLabel, eventText, hardwarePresent, healthItems, recentSafetyEvents, servoItems, stateWarns } from './hardware';

describe('hardware status', () => {
  it('is present only when labd reports a backend', () => {
    expect(hardwarePresent({ backend: 'none' })).toBe(false);
    expect(hardwarePresent(null)).toBe(false);
    expect(hardwarePresent({ backend: 'hardware' })).toBe(true);
  });
  it('lists cycle, mean and the error counters, flagging non-zero counters', () => {
    const items = healthItems({ backend: 'hardware', health: { cycle_ms: 1.234567, mean_cycle_ms: 1.5, retries: 0, timeouts: 2, checksum_errors: 0 } });
    expect(items.map((i) => i.key)).toEqual(['cycle_ms', 'mean_cycle_ms', 'retries', 'timeouts', 'checksum_errors']);
    expect(items[0].text).toBe('1.23 ms');
    expect(items[3]).toMatchObject({ text: '2', warn: true });
    expect(items[2].warn).toBe(false);
  });
  it('shows dashes when the health is missing', () => {
    expect(healthItems({ backend: 'hardware' }).every((i) => i.text === '—' && !i.warn)).toBe(true);
  });
  it('describes the arm state and the run backend', () => {
    expect(armStateText({ backend: 'hardware', arm: 'COOL', owner: '7', holding: true })).toBe('COOL · run #7 · holding');
    expect(armStateText({ backend: 'hardware', arm: 'COOL', owner: null, torque_off: true })).toBe('COOL · free · torque off');
    expect(backendLabel('hardware')).toBe('hardware');
    expect(backendLabel(undefined)).toBe('simulation');
    expect(backendLabel('sim')).toBe('simulation');
  });
});

describe('hardware state as read back', () => {
  it('never says torque off unless the server read it back', () => {
    expect(armStateText({ backend: 'hardware', arm: 'COOL', owner: null, torque_off: false, state: 'torque_unconfirmed' })).toBe(
      'COOL · free · torque not confirmed off',
    );
    expect(armStateText({ backend: 'hardware', arm: 'COOL', owner: '3', state: 'moving_to_start' })).toBe('COOL · run #3 · moving to the start position');
    expect(stateWarns({ backend: 'hardware', state: 'disconnected' })).toBe(true);
    expect(stateWarns({ backend: 'hardware', state: 'ready' })).toBe(false);
  });
  it('flags servos whose torque is unknown, or on while nobody runs', () => {
    const s = {
      backend: 'hardware',
      owner: null,
      servos: [
        { id: 1, joint: '1R', torque: 'off' },
        { id: 2, joint: '4R', torque: 'on' },
        { id: 3, joint: '7R', torque: 'unknown' },
      ],
    };
    expect(servoItems(s).map((i) => [i.text, i.warn])).toEqual([
      ['1R torque off', false],
      ['4R torque on', true],
      ['7R torque unknown', true],
    ]);
    expect(servoItems({ ...s, owner: '5' })[1].warn).toBe(false);
  });
  it('words safety events and keeps the newest first', () => {
    expect(eventText({ kind: 'saturation', joint: 1, joint_name: '4R', what: 'torque, speed', duration: 0.4213, t: 3.1 })).toBe(
      '4R saturated (torque, speed) for 0.42 s at 3.1 s',
    );
    expect(eventText({ kind: 'emergency_stop', joint: -1 })).toBe('arm emergency stop');
    expect(eventText({ kind: 'overrun', joint: -1, what: 'started late', duration: 0.005, t: 4.44 })).toBe(
      'arm overran its period (started late) for 0.005 s at 4.4 s',
    );
    const s = { backend: 'hardware', events: [{ kind: 'approach_done', safety: false }, { kind: 'overrun', safety: true }, { kind: 'hold', safety: true }] };
    expect(recentSafetyEvents(s).map((e) => e.kind)).toEqual(['hold', 'overrun']);
  });
});
