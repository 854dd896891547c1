// The arm view's task-space part (issue 13 round 2): walls where the preset puts them, the
// contact force as an arrow at the tool that grows with |F| (capped), none without contact.
import { describe, expect, it } from 'vitest';
import { ARROW_MAX, armFrame3, forceArrow, wallPatch } from './armscene';
import type { Wall } from './types';

const floor: Wall = { name: 'horizontal z = 0.33 m', normal: [0, 0, 1], point: [0, 0, 0.33], stiffness: 10000 };
const side: Wall = { name: 'vertical x = 0.15 m', normal: [-1, 0, 0], point: [0.15, 0, 0], stiffness: 2000 };

describe('arm view: walls and the contact force', () => {
  it('puts a patch of each wall in its plane, around where the tool projects onto it', () => {
    const p = wallPatch(floor, [0.2, 0.1, 0.5], 0.3);
    for (const c of p.corners) expect(c[2]).toBeCloseTo(0.33);
    const cx = p.corners.reduce((a, c) => a + c[0], 0) / 4;
    const cy = p.corners.reduce((a, c) => a + c[1], 0) / 4;
    expect([cx, cy]).toEqual([expect.closeTo(0.2), expect.closeTo(0.1)]);
    const q = wallPatch(side, [0.1, 0.2, 0.4]);
    for (const c of q.corners) expect(c[0]).toBeCloseTo(0.15);
    expect(Math.hypot(q.corners[0][1] - q.corners[1][1], q.corners[0][2] - q.corners[1][2])).toBeCloseTo(0.3);
    // a normal that is not unit is made unit
    expect(wallPatch({ ...floor, normal: [0, 0, 4] }, [0, 0, 1]).normal).toEqual([0, 0, 1]);
  });
  it('draws the force at the tool in its direction, longer for larger forces up to a cap', () => {
    const a = forceArrow([0.2, 0.2, 0.33], [0, 0, 20]);
    expect(a?.from).toEqual([0.2, 0.2, 0.33]);
    expect(a?.magnitude).toBeCloseTo(20);
    expect(a?.vec[0]).toBeCloseTo(0);
    expect(a?.vec[2]).toBeGreaterThan(0);
    const b = forceArrow([0, 0, 0], [0, 0, 40]);
    expect(b!.vec[2]).toBeGreaterThan(a!.vec[2]);
    expect(forceArrow([0, 0, 0], [0, 0, 1e5])!.vec[2]).toBeCloseTo(ARROW_MAX);
    expect(forceArrow([0, 0, 0], [0, 0, 0])).toBeNull();
    expect(forceArrow(null, [0, 0, 5])).toBeNull();
    expect(forceArrow([0, 0, 0], [NaN, NaN, NaN])).toBeNull();
  });
  it('builds a task-space frame from x, x_d and F, and a joint-space one without them', () => {
    const chain: [number, number, number][] = [[0, 0, 0], [0, 0, 0.3], [0.2, 0.2, 0.34]];
    const f = armFrame3(chain, [], [0.2, 0.2, 0.34], [0.3, 0.3, 0.3], [0, 0, 12], [floor, side]);
    expect(f.walls).toHaveLength(2);
    expect(f.tool).toEqual([0.2, 0.2, 0.34]);
    expect(f.target).toEqual([0.3, 0.3, 0.3]);
    expect(f.force?.magnitude).toBeCloseTo(12);
    const j = armFrame3(chain, chain, [NaN, NaN, NaN], [NaN, NaN, NaN], [NaN, NaN, NaN], []);
    expect([j.tool, j.target, j.force, j.walls.length]).toEqual([null, null, null, 0]);
  });
});
