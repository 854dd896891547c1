// The arm drawn on a 2D canvas: an orthographic projection of a 3D frame (the fallback where
// WebGL is not available), or the 2D arms (cart-pendulum, planar links) as they are.
import { framePoints, type ArmFrame, type Vec3 } from '../../lib/armscene';
import { project } from '../../lib/armmodel';
import { themeColors } from '../plots/axes';

export const VIEW_AZ = 0.8;
export const VIEW_EL = 0.35;

export interface ArmRenderer {
  readonly kind: 'webgl' | 'canvas';
  readonly canvas: HTMLCanvasElement;
  draw(f: ArmFrame, W: number, H: number, cartpole: boolean): void;
  dispose(): void;
}

export class CanvasRenderer implements ArmRenderer {
  readonly kind = 'canvas' as const;
  readonly canvas = document.createElement('canvas');

  draw(f: ArmFrame, W: number, H: number, cartpole: boolean): void {
    const dpr = devicePixelRatio;
    if (this.canvas.width !== W * dpr || this.canvas.height !== H * dpr) {
      this.canvas.width = W * dpr;
      this.canvas.height = H * dpr;
      this.canvas.style.width = `${W}px`;
      this.canvas.style.height = `${H}px`;
    }
    const ctx = this.canvas.getContext('2d')!;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, W, H);
    const c = themeColors();
    const P = (p: Vec3): [number, number] => (f.dims === 3 ? project(p, VIEW_AZ, VIEW_EL) : [p[0], p[1]]);
    const all = framePoints(f).map(P);
    if (!all.length) return;
    let [x0, x1, y0, y1] = [Infinity, -Infinity, Infinity, -Infinity];
    for (const [x, y] of all) [x0, x1, y0, y1] = [Math.min(x0, x), Math.max(x1, x), Math.min(y0, y), Math.max(y1, y)];
    const span = Math.max(x1 - x0, y1 - y0, 1e-3) * 1.25;
    const cx = (x0 + x1) / 2;
    const cy = (y0 + y1) / 2;
    const s = Math.min(W, H) / span;
    const X = (x: number) => W / 2 + (x - cx) * s;
    const Y = (y: number) => H / 2 - (y - cy) * s;
    const S = (p: Vec3): [number, number] => {
      const [a, b] = P(p);
      return [X(a), Y(b)];
    };
    // the floor line (2D) and the walls (3D: patches of their planes around the tool)
    ctx.strokeStyle = c.grid;
    ctx.beginPath();
    ctx.moveTo(0, Y(0));
    ctx.lineTo(W, Y(0));
    ctx.stroke();
    for (const w of f.walls) {
      ctx.save();
      ctx.fillStyle = c.kinds.gain;
      ctx.strokeStyle = c.kinds.gain;
      ctx.globalAlpha = 0.18;
      ctx.beginPath();
      w.corners.forEach((p, i) => (i ? ctx.lineTo(...S(p)) : ctx.moveTo(...S(p))));
      ctx.closePath();
      ctx.fill();
      ctx.globalAlpha = 0.6;
      ctx.stroke();
      ctx.restore();
    }
    const chain = (pts: Vec3[], ghost: boolean) => {
      if (!pts.length) return;
      ctx.save();
      ctx.lineCap = 'round';
      ctx.lineJoin = 'round';
      ctx.lineWidth = ghost ? 3 : 6;
      ctx.strokeStyle = ghost ? c.ref : '#4da3ff';
      if (ghost) {
        ctx.setLineDash([6, 5]);
        ctx.globalAlpha = 0.7;
      }
      ctx.beginPath();
      pts.forEach((p, i) => (i ? ctx.lineTo(...S(p)) : ctx.moveTo(...S(p))));
      ctx.stroke();
      if (cartpole) {
        const [bx, by] = S(pts[0]);
        ctx.strokeRect(bx - 14, by - 8, 28, 16);
      }
      ctx.restore();
      if (!ghost) {
        ctx.fillStyle = c.fg;
        for (const p of pts) {
          ctx.beginPath();
          ctx.arc(...S(p), 3, 0, 2 * Math.PI);
          ctx.fill();
        }
      }
    };
    chain(f.ghost, true);
    chain(f.measured, false);
    if (f.target) {
      const [tx, ty] = S(f.target);
      ctx.strokeStyle = c.ref;
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      ctx.arc(tx, ty, 5, 0, 2 * Math.PI);
      ctx.stroke();
    }
    if (f.force) {
      const [ax, ay] = S(f.force.from);
      const [bx, by] = S([f.force.from[0] + f.force.vec[0], f.force.from[1] + f.force.vec[1], f.force.from[2] + f.force.vec[2]]);
      const a = Math.atan2(by - ay, bx - ax);
      ctx.strokeStyle = ctx.fillStyle = '#ffd23d';
      ctx.lineWidth = 2.5;
      ctx.beginPath();
      ctx.moveTo(ax, ay);
      ctx.lineTo(bx, by);
      ctx.stroke();
      ctx.beginPath();
      ctx.moveTo(bx, by);
      ctx.lineTo(bx - 9 * Math.cos(a - 0.4), by - 9 * Math.sin(a - 0.4));
      ctx.lineTo(bx - 9 * Math.cos(a + 0.4), by - 9 * Math.sin(a + 0.4));
      ctx.closePath();
      ctx.fill();
    }
  }

  dispose(): void {}
}
