// Which view draws a run's arm: the COOL arm in 3D from its URDF (cool3 drives joints 1, 4 and 7;
// cool7 all seven), the cart-pendulum and planar two-link arms in 2D. Pure, so it is unit-tested.

export type ArmKind = { kind: 'urdf'; robot: string; joints: string[] } | { kind: 'cartpole' } | { kind: 'planar'; links: number } | null;

export function armKind(plant: unknown, dof: number): ArmKind {
  const model = String((plant as { model?: unknown } | null)?.model ?? '');
  if (model === 'cool3') return { kind: 'urdf', robot: 'cool_arm', joints: ['joint1', 'joint4', 'joint7'] };
  if (/^cool(7)?$|^cool7/.test(model)) return { kind: 'urdf', robot: 'cool_arm', joints: Array.from({ length: 7 }, (_, i) => `joint${i + 1}`).slice(0, Math.max(1, dof)) };
  if (/cart/.test(model)) return { kind: 'cartpole' };
  if (dof >= 1 && dof <= 3) return { kind: 'planar', links: dof };
  return null;
}

/** Points of a planar chain of equal links (angles relative, from straight up), in link lengths. */
export function planarPoints(q: number[]): [number, number][] {
  const pts: [number, number][] = [[0, 0]];
  let a = 0;
  let x = 0;
  let y = 0;
  for (const qi of q) {
    a += qi;
    x += Math.sin(a);
    y += Math.cos(a);
    pts.push([x, y]);
  }
  return pts;
}

/** Orthographic view of a 3D point (z up) from azimuth az and elevation el (radians): [right, up]. */
export function project([x, y, z]: [number, number, number], az: number, el: number): [number, number] {
  const r = x * Math.cos(az) - y * Math.sin(az);
  const d = x * Math.sin(az) + y * Math.cos(az);
  return [r, z * Math.cos(el) - d * Math.sin(el)];
}
