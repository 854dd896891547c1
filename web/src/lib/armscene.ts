// What the arm view draws, independent of how (WebGL or a 2D canvas): the measured chain, the
// reference as a ghost, and on a task-space run the tool point, its reference x_d, the contact
// walls of the preset (as patches of their planes around the tool) and the contact force as an
// arrow at the tool. World frame of the task-space channels (m, z up). Pure, so it is unit-tested.
import type { Wall } from './types';

export type Vec3 = [number, number, number];

export interface WallPatch {
  name: string;
  /** corners of a square patch of the wall's plane, in order */
  corners: [Vec3, Vec3, Vec3, Vec3];
  normal: Vec3;
}

export interface ForceArrow {
  from: Vec3;
  /** drawn vector (m): the force's direction, its length growing with |F| up to ARROW_MAX */
  vec: Vec3;
  /** |F| in N */
  magnitude: number;
}

export interface ArmFrame {
  /** 2: drawn in the x–y plane as is (cart-pendulum, planar arms); 3: a 3D arm */
  dims: 2 | 3;
  measured: Vec3[];
  ghost: Vec3[];
  tool: Vec3 | null;
  target: Vec3 | null;
  walls: WallPatch[];
  force: ForceArrow | null;
}

/** Arrow length per newton, and its longest drawn length (m). */
export const ARROW_PER_N = 0.004;
export const ARROW_MAX = 0.2;
/** Forces below this (N) are no contact: no arrow. */
export const FORCE_MIN = 0.05;

const sub = (a: Vec3, b: Vec3): Vec3 => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a: Vec3, b: Vec3): Vec3 => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a: Vec3, s: number): Vec3 => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a: Vec3, b: Vec3) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a: Vec3, b: Vec3): Vec3 => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a: Vec3) => Math.hypot(a[0], a[1], a[2]);
const finite = (a: number[]) => a.length > 0 && a.every((x) => Number.isFinite(x));

/**
 * A square patch (side `size`, m) of a wall's plane, centred where `near` projects onto it
 * (the tool, so that the patch is where the contact happens).
 */
export function wallPatch(w: Wall, near: Vec3, size = 0.3): WallPatch {
  const n0 = w.normal as Vec3;
  const len = norm(n0) || 1;
  const n = scale(n0, 1 / len);
  const p = w.point as Vec3;
  const centre = sub(near, scale(n, dot(sub(near, p), n)));
  // two directions in the plane
  const helper: Vec3 = Math.abs(n[2]) < 0.9 ? [0, 0, 1] : [1, 0, 0];
  const u = cross(n, helper);
  const uu = scale(u, 1 / norm(u));
  const vv = cross(n, uu);
  const h = size / 2;
  const c = (a: number, b: number) => add(centre, add(scale(uu, a * h), scale(vv, b * h)));
  return { name: w.name, corners: [c(-1, -1), c(1, -1), c(1, 1), c(-1, 1)], normal: n };
}

/** The force arrow at the tool, or null without contact (or without force channels). */
export function forceArrow(tool: Vec3 | null, f: number[]): ForceArrow | null {
  if (!tool || f.length !== 3 || !finite(f)) return null;
  const F = f as Vec3;
  const m = norm(F);
  if (m < FORCE_MIN) return null;
  const len = Math.min(ARROW_MAX, m * ARROW_PER_N);
  return { from: tool, vec: scale(F, len / m), magnitude: m };
}

/**
 * The frame of a 3D arm: the chain's points for the measured q and (if finite) the reference
 * pose, plus the task-space part when x (tool), x_d and F are given (NaN where the run has none).
 */
export function armFrame3(measured: Vec3[], ghost: Vec3[], x: number[], xd: number[], f: number[], walls: Wall[]): ArmFrame {
  const tool = x.length === 3 && finite(x) ? (x as Vec3) : null;
  const target = xd.length === 3 && finite(xd) ? (xd as Vec3) : null;
  const near = tool ?? measured[measured.length - 1] ?? [0, 0, 0];
  return { dims: 3, measured, ghost, tool, target, walls: walls.map((w) => wallPatch(w, near)), force: forceArrow(tool, f) };
}

/** Every point of a frame (to fit the view around). */
export function framePoints(f: ArmFrame): Vec3[] {
  const pts: Vec3[] = [...f.measured, ...f.ghost];
  if (f.tool) pts.push(f.tool);
  if (f.target) pts.push(f.target);
  if (f.force) pts.push(add(f.force.from, f.force.vec));
  return pts;
}
