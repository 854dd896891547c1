import { describe, expect, it } from 'vitest';
import { armKind, planarPoints, project } from './armmodel';

describe('arm view model (new capability)', () => {
  it('draws the COOL arm from its URDF, cart-pendulum and two-link arms in 2D', () => {
    expect(armKind({ model: 'cool3' }, 3)).toEqual({ kind: 'urdf', robot: 'cool_arm', joints: ['joint1', 'joint4', 'joint7'] });
    expect(armKind({ model: 'cart_pendulum' }, 2)).toEqual({ kind: 'cartpole' });
    expect(armKind({ model: 'two_link_point_mass' }, 2)).toEqual({ kind: 'planar', links: 2 });
  });
  it('chains planar links from straight up', () => {
    const p = planarPoints([0, Math.PI / 2]);
    expect(p[1][0]).toBeCloseTo(0, 12);
    expect(p[1][1]).toBeCloseTo(1, 12);
    expect(p[2][0]).toBeCloseTo(1, 12);
    expect(p[2][1]).toBeCloseTo(1, 12);
  });
  it('projects z up to screen up', () => {
    expect(project([0, 0, 1], 0.7, 0.3)[1]).toBeCloseTo(Math.cos(0.3), 12);
  });
});
