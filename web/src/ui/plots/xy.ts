// An XY plot on a canvas: y against x over the visible time window (phase portraits,
// task-space paths), with guide lines (s = 0, walls), nice ticks and the latest point marked.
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
      h('div', { class: 'xy-legend' }, h('span', null, `${def.y.label} [${def.y.unit}] against ${def.x.label} [${def.x.unit}]`), ...def.guides.map((g) => h('span', { class: 'guide' }, `— ${g.label}`)), def.note ? h('span', { class: 'muted' }, def.note) : null),
    );
  }

  setWidth(w: number): void {
    this.w = Math.max(160, Math.floor(w));
  }

  draw(d: XYData | undefined): void {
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
    const [x0, x1] = d && d.x.length ? paddedRange(d.lo[0], d.hi[0]) : [-1, 1];
    const [y0, y1] = d && d.x.length ? paddedRange(d.lo[1], d.hi[1]) : [-1, 1];
    const X = (v: number) => L + ((v - x0) / (x1 - x0)) * pw;
    const Y = (v: number) => T + ph - ((v - y0) / (y1 - y0)) * ph;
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
    ctx.setLineDash([]);
    if (d && d.x.length) {
      ctx.strokeStyle = '#4da3ff';
      ctx.lineWidth = 1.25;
      ctx.beginPath();
      let pen = false;
      for (let i = 0; i < d.x.length; i++) {
        const vx = d.x[i];
        const vy = d.y[i];
        if (vx !== vx || vy !== vy) {
          pen = false;
          continue;
        }
        if (pen) ctx.lineTo(X(vx), Y(vy));
        else ctx.moveTo(X(vx), Y(vy));
        pen = true;
      }
      ctx.stroke();
      const n = d.x.length - 1;
      ctx.fillStyle = c.fg;
      ctx.beginPath();
      ctx.arc(X(d.x[n]), Y(d.y[n]), 3.5, 0, 2 * Math.PI);
      ctx.fill();
    }
    ctx.restore();
    this.cell.dataset.points = String(d?.x.length ?? 0);
  }
}
