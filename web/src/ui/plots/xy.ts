// An XY plot on a canvas: y against x over the visible time window (phase portraits,
// task-space paths), with guide lines (s = 0, walls with their solid side shaded), an optional
// reference path drawn dashed (x_d against z_d), nice ticks and the latest point marked.
import { niceTicks, paddedRange, tickLabels } from '../../lib/ticks';
import type { XYPlotDef } from '../../lib/plotdefs';
import type { XYData } from '../../lib/store';
import { h } from '../dom';
import { themeColors } from './axes';

export class XYPlot {
  readonly cell: HTMLElement;
  private canvas: HTMLCanvasElement;
  private w = 300;
  private hgt: number;
  constructor(
    readonly def: XYPlotDef,
    height: number,
  ) {
    this.hgt = height + 30;
    this.canvas = h('canvas', { 'aria-label': `${def.title}: ${def.y.label} against ${def.x.label}`, role: 'img' });
    this.cell = h(
      'div',
      { class: 'plot xy', 'data-plot': def.id, 'data-kind': 'xy' },
      h('div', { class: 'plot-title' }, def.title),
      this.canvas,
      h('div', { class: 'xy-legend' }, h('span', null, `${def.y.label} [${def.y.unit}] against ${def.x.label} [${def.x.unit}]`), def.ref ? h('span', { class: 'guide ref' }, `- - ${def.ref.label} (reference)`) : null, ...def.guides.map((g) => h('span', { class: 'guide' }, `— ${g.label}`)), def.note ? h('span', { class: 'muted' }, def.note) : null),
    );
  }

  setWidth(w: number): void {
    this.w = Math.max(160, Math.floor(w));
  }

  draw(d: XYData | undefined, ref?: XYData): void {
    const dpr = devicePixelRatio;
    const W = this.w;
    const H = this.hgt;
    if (this.canvas.width !== W * dpr || this.canvas.height !== H * dpr) {
      this.canvas.width = W * dpr;
      this.canvas.height = H * dpr;
      this.canvas.style.width = `${W}px`;
      this.canvas.style.height = `${H}px`;
    }
    const ctx = this.canvas.getContext('2d')!;
    const c = themeColors();
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, W, H);
    const L = 48;
    const B = 22;
    const T = 6;
    const R = 8;
    const pw = W - L - R;
    const ph = H - T - B;
    // the range holds the path, the reference and the walls (vertical and horizontal guides)
    let [lx, hx, ly, hy] = [Infinity, -Infinity, Infinity, -Infinity];
    for (const p of [d, ref]) {
      if (!p || !p.x.length) continue;
      [lx, hx, ly, hy] = [Math.min(lx, p.lo[0]), Math.max(hx, p.hi[0]), Math.min(ly, p.lo[1]), Math.max(hy, p.hi[1])];
    }
    const any = lx <= hx;
    if (any)
      for (const g of this.def.guides) {
        if (g.type === 'vline') [lx, hx] = [Math.min(lx, g.x), Math.max(hx, g.x)];
        if (g.type === 'hline') [ly, hy] = [Math.min(ly, g.y), Math.max(hy, g.y)];
      }
    const [x0, x1] = any ? paddedRange(lx, hx) : [-1, 1];
    const [y0, y1] = any ? paddedRange(ly, hy) : [-1, 1];
    const X = (v: number) => L + ((v - x0) / (x1 - x0)) * pw;
    const Y = (v: number) => T + ph - ((v - y0) / (y1 - y0)) * ph;
    /** Strokes the points in order; a NaN in x or y lifts the pen (a gap in the path). */
    const polyline = (p: { x: ArrayLike<number>; y: ArrayLike<number> }) => {
      ctx.beginPath();
      let pen = false;
      for (let i = 0; i < p.x.length; i++) {
        const vx = p.x[i];
        const vy = p.y[i];
        if (Number.isNaN(vx) || Number.isNaN(vy)) {
          pen = false;
          continue;
        }
        if (pen) ctx.lineTo(X(vx), Y(vy));
        else ctx.moveTo(X(vx), Y(vy));
        pen = true;
      }
      ctx.stroke();
    };
    ctx.font = '12px system-ui, sans-serif';
    ctx.strokeStyle = c.grid;
    ctx.fillStyle = c.axis;
    ctx.lineWidth = 1;
    const xt = niceTicks(x0, x1, Math.max(3, Math.floor(pw / 80)));
    const yt = niceTicks(y0, y1, 4);
    tickLabels(xt).forEach((lab, i) => {
      const x = X(xt[i]);
      ctx.beginPath();
      ctx.moveTo(x, T);
      ctx.lineTo(x, T + ph);
      ctx.stroke();
      ctx.fillText(lab, x - ctx.measureText(lab).width / 2, H - 6);
    });
    tickLabels(yt).forEach((lab, i) => {
      const y = Y(yt[i]);
      ctx.beginPath();
      ctx.moveTo(L, y);
      ctx.lineTo(L + pw, y);
      ctx.stroke();
      ctx.fillText(lab, L - 4 - ctx.measureText(lab).width, y + 4);
    });
    ctx.save();
    ctx.beginPath();
    ctx.rect(L, T, pw, ph);
    ctx.clip();
    // the solid side of each wall, shaded
    ctx.fillStyle = c.kinds.gain;
    ctx.globalAlpha = 0.12;
    for (const g of this.def.guides) {
      if (!g.solid) continue;
      ctx.beginPath();
      if (g.type === 'vline') ctx.rect(g.solid === 'right' ? X(g.x) : L, T, g.solid === 'right' ? L + pw - X(g.x) : X(g.x) - L, ph);
      else if (g.type === 'hline') ctx.rect(L, g.solid === 'above' ? T : Y(g.y), pw, g.solid === 'above' ? Y(g.y) - T : T + ph - Y(g.y));
      else {
        const yEdge = g.solid === 'above' ? T : T + ph;
        ctx.moveTo(X(x0), Y(g.slope * x0 + g.intercept));
        ctx.lineTo(X(x1), Y(g.slope * x1 + g.intercept));
        ctx.lineTo(X(x1), yEdge);
        ctx.lineTo(X(x0), yEdge);
        ctx.closePath();
      }
      ctx.fill();
    }
    ctx.globalAlpha = 1;
    ctx.strokeStyle = c.kinds.gain;
    ctx.setLineDash([5, 4]);
    for (const g of this.def.guides) {
      ctx.beginPath();
      if (g.type === 'line') {
        ctx.moveTo(X(x0), Y(g.slope * x0 + g.intercept));
        ctx.lineTo(X(x1), Y(g.slope * x1 + g.intercept));
      } else if (g.type === 'vline') {
        ctx.moveTo(X(g.x), T);
        ctx.lineTo(X(g.x), T + ph);
      } else {
        ctx.moveTo(L, Y(g.y));
        ctx.lineTo(L + pw, Y(g.y));
      }
      ctx.stroke();
    }
    if (ref && ref.x.length) {
      ctx.strokeStyle = c.ref;
      ctx.lineWidth = 1.25;
      ctx.setLineDash([6, 4]);
      polyline(ref);
    }
    ctx.setLineDash([]);
    if (d && d.x.length) {
      ctx.strokeStyle = '#4da3ff';
      ctx.lineWidth = 1.25;
      polyline(d);
      const n = d.x.length - 1;
      ctx.fillStyle = c.fg;
      ctx.beginPath();
      ctx.arc(X(d.x[n]), Y(d.y[n]), 3.5, 0, 2 * Math.PI);
      ctx.fill();
    }
    ctx.restore();
    this.cell.dataset.points = String(d?.x.length ?? 0);
    this.cell.dataset.refPoints = String(ref?.x.length ?? 0);
    this.cell.dataset.guides = String(this.def.guides.length);
  }
}
