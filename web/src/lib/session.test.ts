import { describe, expect, it } from 'vitest';
import { can, fmtLeft, needsSignIn, refusal, runRefusal, sentence, sessionText, watchersText, whoText, type HardwareSession, type Me } from './session';

const student: Me = {
  mode: 'accounts',
  user: { id: 3, name: 'alice', display_name: 'Alice A.', role: 'student', class: 'ctrl101' },
  via: 'session',
  permissions: { start_run: { allowed: true }, manage_users: { allowed: false, reason: 'students may not manage this user' } },
};

describe('session', () => {
  it('single-user mode allows everything; accounts mode follows the permissions', () => {
    const single: Me = { mode: 'single-user', user: null, via: null, permissions: {} };
    expect(can(single, 'delete_run')).toBe(true);
    expect(can(student, 'start_run')).toBe(true);
    expect(can(student, 'manage_users')).toBe(false);
    expect(can(student, 'unknown_action')).toBe(false);
    expect(refusal(student, 'manage_users')).toBe('Students may not manage this user.');
    expect(refusal(student, 'start_run')).toBeNull();
    expect(needsSignIn({ ...student, user: null })).toBe(true);
    expect(needsSignIn(single)).toBe(false);
  });
  it('the header names the user, role and class', () => {
    expect(whoText(student)).toBe('Alice A. · student · ctrl101');
    expect(whoText({ mode: 'single-user', user: null, via: null, permissions: {} })).toBe('single-user mode');
  });
  it('a run refusal comes with its reason', () => {
    expect(runRefusal({ control: true, delete: 'a student may delete this run only when it is their own' }, 'delete')).toBe('A student may delete this run only when it is their own.');
    expect(runRefusal({ control: true }, 'control')).toBeNull();
    expect(runRefusal(undefined, 'control')).toBeNull();
    expect(sentence('done!')).toBe('Done!');
  });
  it('time left and the hardware session line', () => {
    expect(fmtLeft(5)).toBe('5 s');
    expect(fmtLeft(245)).toBe('4 min 05 s');
    expect(fmtLeft(3720)).toBe('1 h 02 min');
    expect(fmtLeft(null)).toBe('');
    const s: HardwareSession = {
      slot: { id: 1, start: '2026-12-14T14:00:00Z', end: '2026-12-14T14:30:00Z', left_s: 600, holder: { name: 'alice', display_name: 'Alice' } },
      next: { id: 2, start: '2026-12-14T14:30:00Z', end: '2026-12-14T15:00:00Z', left_s: 2400, holder: { name: 'bob', display_name: 'Bob' } },
      run: 12,
      driver: { name: 'alice', display_name: 'Alice' },
      left_s: 200,
      watchers: [
        { name: 'alice', display_name: 'Alice', role: 'student' },
        { name: 'bob', display_name: 'Bob', role: 'student' },
        { name: 'olga', display_name: 'Olga', role: 'observer' },
      ],
      you: { drive: { allowed: true }, estop: { allowed: true }, holds_slot: true },
    };
    expect(sessionText(s)).toBe('Alice drives run #12 · 3 min 20 s left · next: Bob at 14:30 UTC');
    expect(watchersText(s)).toBe('watching: Bob, Olga (observer)');
    expect(sessionText({ ...s, run: null, driver: null })).toBe('slot of Alice until 14:30 UTC · next: Bob at 14:30 UTC');
  });
});
