import { describe, expect, it } from 'vitest';
import { plainWords } from './plain';

describe('plain words (finding 10)', () => {
  const cases: [string, string][] = [
    ["Yang et al.'s two-link arm (SPEC 2.2) tracks q_d1", "Yang et al.'s two-link arm tracks q_d1"],
    ['The cart-pendulum of Table 2.1 (SPEC 2.3, q = [y, θ], θ = 0 upright) starts', 'The cart-pendulum of Table 2.1 (q = [y, θ], θ = 0 upright) starts'],
    ['servos (SPEC 2.6: P loop with k_p = 23 N·m/rad)', 'servos (P loop with k_p = 23 N·m/rad)'],
    ['the arm (joints 1R, 4R, 7R; SPEC 2.4) driven', 'the arm (joints 1R, 4R, 7R) driven'],
    ['(a 10 rad measurement error is not physical; SPEC 4).', '(a 10 rad measurement error is not physical).'],
    ['(2.5)–(2.30), (2.17) corrected per SPEC 3', '(2.5)–(2.30), (2.17) corrected'],
    ['(A.76), SPEC 3', '(A.76)'],
    ['SPEC 3', ''],
    ['saturation of the disturbance estimate ŵ (not given in the thesis; see the header)', 'saturation of the disturbance estimate ŵ (not given in the thesis)'],
  ];
  for (const [a, b] of cases) it(`"${a.slice(0, 40)}…"`, () => expect(plainWords(a)).toBe(b));
  it('leaves equation numbers and ordinary text alone', () => {
    expect(plainWords('slope of the sliding surface s = ė + Λe (2.35)')).toBe('slope of the sliding surface s = ė + Λe (2.35)');
    expect(plainWords(undefined)).toBe('');
  });
});
