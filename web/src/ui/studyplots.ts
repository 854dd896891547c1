// The study page's three plots, drawn on a canvas: a scatter of two measures with the Pareto
// front, a heat map over two gains, and a histogram. (uPlot draws time series; a heat map
// and a clickable scatter of up to 10^4–10^5 points are simpler and faster as plain 2D canvas.)
// Each plot keeps what it shows in data-* attributes, so tests read the page, not pixels.
import { fmtNum } from '../lib/format';
import type { HeatMap, Histogram } from '../lib/studies';
import { niceTicks, paddedRange, tickLabels } from '../lib/ticks';
import { h } from './dom';

interface Theme {
  fg: string;
  dim: string;
  grid: string;
  accent: string;
  bad: string;
  ok: string;
  warn: string;
  panel: string;
}

function theme(): Theme {
  const cs = getComputedStyle(document.documentElement);
  const v = (n: string, d: string) => cs.getPropertyValue(n).trim() || d;
  return { fg: v('--fg', '#dbe2ea'), dim: v('--fg-dim', '#8b96a5'), grid: v('--plot-grid', 'rgba(139,150,165,.13)'), accent: v('--accent', '#4da3ff'), bad: v('--bad', '#ff5c6c'), ok: v('--ok', '#3ddc97'), warn: v('--warn', '#ffb02e'), panel: v('--panel', '#181e27') };
}

const PAD = { l: 58, r: 12, t: 10, b: 40 };

/** A canvas sized to its box at the device's pixel ratio; `draw` gets CSS-pixel coordinates. */
class CanvasBox {
  readonly canvas = h('canvas', { class: 'study-canvas' });
  readonly el: HTMLElement;
  width = 0;
  height = 0;
  constructor(label: string, height: number, id: string) {
    this.el = h('figure', { class: 'study-plot', id, 'aria-label': label, style: { height: `${height}px` } }, this.canvas);
    this.canvas.setAttribute('role', 'img');
    this.canvas.setAttribute('aria-label', label);
  }
  context(): CanvasRenderingContext2D | null {
    const r = this.el.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    this.width = Math.max(200, Math.floor(r.width));
    this.height = Math.max(120, Math.floor(r.height));
    this.canvas.width = this.width * dpr;
    this.canvas.height = this.height * dpr;
    this.canvas.style.width = `${this.width}px`;
    this.canvas.style.height = `${this.height}px`;
    const g = this.canvas.getContext('2d');
    if (!g) return null;
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, this.width, this.height);
    g.font = '11px system-ui, sans-serif';
    return g;
  }
}

function axes(g: CanvasRenderingContext2D, t: Theme, w: number, hgt: number, x: [number, number], y: [number, number], xLabel: string, yLabel: string, xTicks = true): void {
  const pw = w - PAD.l - PAD.r;
  const ph = hgt - PAD.t - PAD.b;
  g.strokeStyle = t.grid;
  g.fillStyle = t.dim;
  g.lineWidth = 1;
  const yt = niceTicks(y[0], y[1], 4);
  const yl = tickLabels(yt);
  g.textAlign = 'right';
  g.textBaseline = 'middle';
  yt.forEach((v, i) => {
    const py = PAD.t + ph - ((v - y[0]) / (y[1] - y[0])) * ph;
    g.beginPath();
    g.moveTo(PAD.l, py);
    g.lineTo(PAD.l + pw, py);
    g.stroke();
    g.fillText(yl[i], PAD.l - 4, py);
  });
  if (xTicks) {
    const xt = niceTicks(x[0], x[1], 5);
    const xl = tickLabels(xt);
    g.textAlign = 'center';
    g.textBaseline = 'top';
    xt.forEach((v, i) => {
      const px = PAD.l + ((v - x[0]) / (x[1] - x[0])) * pw;
      g.beginPath();
      g.moveTo(px, PAD.t);
      g.lineTo(px, PAD.t + ph);
      g.stroke();
      g.fillText(xl[i], px, PAD.t + ph + 4);
    });
  }
  g.fillStyle = t.fg;
  g.textAlign = 'center';
  g.textBaseline = 'bottom';
  g.fillText(xLabel, PAD.l + pw / 2, hgt - 2);
  g.save();
  g.translate(11, PAD.t + ph / 2);
  g.rotate(-Math.PI / 2);
  g.textBaseline = 'middle';
  g.fillText(yLabel, 0, 0);
  g.restore();
}

export interface ScatterPoint {
  x: number;
  y: number;
  index: number;
  feasible: boolean;
  diverged: boolean;
}

/** Two measures of every run; feasible runs in colour, the Pareto front (of the feasible ones) joined; a click picks a run. */
export class ScatterPlot {
  private box = new CanvasBox('Scatter of two measures of the runs, with their Pareto front', 300, 'study-scatter');
  readonly el = this.box.el;
  private pts: ScatterPoint[] = [];
  private front: number[] = [];
  private sel: number | null = null;
  private map: ((p: ScatterPoint) => [number, number]) | null = null;
  private labels: [string, string] = ['', ''];
  onPick: (runIndex: number) => void = () => {};

  constructor() {
    this.box.canvas.addEventListener('click', (e) => {
      if (!this.map) return;
      const r = this.box.canvas.getBoundingClientRect();
      const mx = e.clientX - r.left;
      const my = e.clientY - r.top;
      let best = -1;
      let bd = 100;
      this.pts.forEach((p, i) => {
        const [px, py] = this.map!(p);
        const d = (px - mx) ** 2 + (py - my) ** 2;
        if (d < bd) {
          bd = d;
          best = i;
        }
      });
      if (best >= 0) this.onPick(this.pts[best].index);
    });
  }

  set(pts: ScatterPoint[], front: number[], xLabel: string, yLabel: string, selected: number | null): void {
    this.pts = pts;
    this.front = front;
    this.labels = [xLabel, yLabel];
    this.sel = selected;
    this.el.dataset.points = String(pts.length);
    this.el.dataset.front = front.map((i) => pts[i].index).join(',');
    this.draw();
  }

  draw(): void {
    const g = this.box.context();
    if (!g) return;
    const t = theme();
    const { width: w, height: hgt } = this.box;
    if (this.pts.length === 0) {
      g.fillStyle = t.dim;
      g.textAlign = 'center';
      g.fillText('No run has both values defined yet.', w / 2, hgt / 2);
      this.map = null;
      return;
    }
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (const p of this.pts) {
      x0 = Math.min(x0, p.x);
      x1 = Math.max(x1, p.x);
      y0 = Math.min(y0, p.y);
      y1 = Math.max(y1, p.y);
    }
    const xr = paddedRange(x0, x1);
    const yr = paddedRange(y0, y1);
    axes(g, t, w, hgt, xr, yr, this.labels[0], this.labels[1]);
    const pw = w - PAD.l - PAD.r;
    const ph = hgt - PAD.t - PAD.b;
    this.map = (p) => [PAD.l + ((p.x - xr[0]) / (xr[1] - xr[0])) * pw, PAD.t + ph - ((p.y - yr[0]) / (yr[1] - yr[0])) * ph];
    for (const p of this.pts) {
      const [px, py] = this.map(p);
      g.fillStyle = p.diverged ? t.bad : p.feasible ? t.accent : t.dim;
      g.globalAlpha = p.feasible ? 0.85 : 0.5;
      g.fillRect(px - 2, py - 2, 4, 4);
    }
    g.globalAlpha = 1;
    if (this.front.length) {
      g.strokeStyle = t.ok;
      g.lineWidth = 1.5;
      g.beginPath();
      this.front.forEach((i, k) => {
        const [px, py] = this.map!(this.pts[i]);
        if (k === 0) g.moveTo(px, py);
        else g.lineTo(px, py);
      });
      g.stroke();
      g.fillStyle = t.ok;
      for (const i of this.front) {
        const [px, py] = this.map(this.pts[i]);
        g.beginPath();
        g.arc(px, py, 3.5, 0, 2 * Math.PI);
        g.fill();
      }
    }
    const s = this.pts.find((p) => p.index === this.sel);
    if (s) {
      const [px, py] = this.map(s);
      g.strokeStyle = t.warn;
      g.lineWidth = 2;
      g.beginPath();
      g.arc(px, py, 7, 0, 2 * Math.PI);
      g.stroke();
    }
  }
}

/** Colour of a value in [0, 1]: dark blue → teal → yellow (a viridis-like ramp, readable on both themes). */
function ramp(u: number): string {
  const stops = [
    [68, 1, 84],
    [59, 82, 139],
    [33, 145, 140],
    [94, 201, 98],
    [253, 231, 37],
  ];
  const x = Math.min(1, Math.max(0, u)) * (stops.length - 1);
  const k = Math.min(stops.length - 2, Math.floor(x));
  const f = x - k;
  const c = stops[k].map((a, i) => Math.round(a + (stops[k + 1][i] - a) * f));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}

/** A measure over two gains: one cell per gain pair (or bin), crossed out where a run diverged. */
export class HeatPlot {
  private box = new CanvasBox('Heat map of a measure over two gains', 300, 'study-heat');
  readonly el = this.box.el;
  private hm: HeatMap | null = null;
  private labels: [string, string, string] = ['', '', ''];

  set(hm: HeatMap, xLabel: string, yLabel: string, measure: string): void {
    this.hm = hm;
    this.labels = [xLabel, yLabel, measure];
    this.el.dataset.cells = String(hm.cells.length);
    this.el.dataset.size = `${hm.xs.length}x${hm.ys.length}`;
    this.draw();
  }

  draw(): void {
    const g = this.box.context();
    const hm = this.hm;
    if (!g || !hm) return;
    const t = theme();
    const { width: w, height: hgt } = this.box;
    if (!hm.cells.length) {
      g.fillStyle = t.dim;
      g.textAlign = 'center';
      g.fillText('These two gains are not both varied in the runs.', w / 2, hgt / 2);
      return;
    }
    const legend = 46;
    const pw = w - PAD.l - PAD.r - legend;
    const ph = hgt - PAD.t - PAD.b;
    const nx = hm.xs.length;
    const ny = hm.ys.length;
    const cw = pw / nx;
    const ch = ph / ny;
    axes(g, t, w - legend, hgt, [0, 1], [0, 1], this.labels[0], this.labels[1], false);
    // cover the numeric y ticks of axes(): the cells carry their own level labels
    g.clearRect(0, 0, PAD.l - 1, hgt - PAD.b + 2);
    const span = hm.max - hm.min || 1;
    for (const c of hm.cells) {
      const x = PAD.l + c.i * cw;
      const y = PAD.t + ph - (c.j + 1) * ch;
      g.fillStyle = c.mean === null ? t.grid : ramp((c.mean - hm.min) / span);
      g.fillRect(x + 0.5, y + 0.5, cw - 1, ch - 1);
      if (c.diverged > 0) {
        g.strokeStyle = t.bad;
        g.lineWidth = 1.5;
        g.beginPath();
        g.moveTo(x + 3, y + 3);
        g.lineTo(x + cw - 3, y + ch - 3);
        g.moveTo(x + cw - 3, y + 3);
        g.lineTo(x + 3, y + ch - 3);
        g.stroke();
      }
    }
    g.fillStyle = t.dim;
    g.textAlign = 'center';
    g.textBaseline = 'top';
    const every = Math.ceil(nx / Math.max(1, Math.floor(pw / 44)));
    hm.xs.forEach((v, i) => i % every === 0 && g.fillText(fmtNum(v, 3), PAD.l + (i + 0.5) * cw, PAD.t + ph + 4));
    g.textAlign = 'right';
    g.textBaseline = 'middle';
    const everyY = Math.ceil(ny / Math.max(1, Math.floor(ph / 16)));
    hm.ys.forEach((v, j) => j % everyY === 0 && g.fillText(fmtNum(v, 3), PAD.l - 4, PAD.t + ph - (j + 0.5) * ch));
    g.fillStyle = t.fg;
    g.save();
    g.translate(11, PAD.t + ph / 2);
    g.rotate(-Math.PI / 2);
    g.textAlign = 'center';
    g.fillText(this.labels[1], 0, 0);
    g.restore();
    // colour legend
    const lx = w - PAD.r - legend + 14;
    for (let k = 0; k < ph; k++) {
      g.fillStyle = ramp(1 - k / ph);
      g.fillRect(lx, PAD.t + k, 10, 1);
    }
    g.fillStyle = t.dim;
    g.textAlign = 'left';
    g.textBaseline = 'bottom';
    g.fillText(fmtNum(hm.max, 3), lx - 12, PAD.t - 1);
    g.textBaseline = 'top';
    g.fillText(fmtNum(hm.min, 3), lx - 12, PAD.t + ph + 2);
  }
}

/** Counts of a measure's values in equal bins. */
export class HistPlot {
  private box = new CanvasBox('Histogram of a measure over the sampled plants', 220, 'study-hist');
  readonly el = this.box.el;
  private hist: Histogram | null = null;
  private label = '';

  set(hist: Histogram, label: string): void {
    this.hist = hist;
    this.label = label;
    this.el.dataset.values = String(hist.values);
    this.el.dataset.bins = String(hist.counts.length);
    this.draw();
  }

  draw(): void {
    const g = this.box.context();
    const hs = this.hist;
    if (!g || !hs) return;
    const t = theme();
    const { width: w, height: hgt } = this.box;
    if (!hs.values) {
      g.fillStyle = t.dim;
      g.textAlign = 'center';
      g.fillText('No defined value to count.', w / 2, hgt / 2);
      return;
    }
    const lo = hs.edges[0];
    const hi = hs.edges[hs.edges.length - 1];
    const xr: [number, number] = hi > lo ? [lo, hi] : [lo - 1, hi + 1];
    const top = Math.max(...hs.counts);
    axes(g, t, w, hgt, xr, [0, top * 1.1], this.label, 'runs');
    const pw = w - PAD.l - PAD.r;
    const ph = hgt - PAD.t - PAD.b;
    g.fillStyle = t.accent;
    hs.counts.forEach((n, k) => {
      const a = hi > lo ? hs.edges[k] : xr[0] + 0.4 * (xr[1] - xr[0]);
      const b = hi > lo ? hs.edges[k + 1] : xr[0] + 0.6 * (xr[1] - xr[0]);
      const x = PAD.l + ((a - xr[0]) / (xr[1] - xr[0])) * pw;
      const x2 = PAD.l + ((b - xr[0]) / (xr[1] - xr[0])) * pw;
      const y = PAD.t + ph - (n / (top * 1.1)) * ph;
      g.fillRect(x + 1, y, Math.max(1, x2 - x - 2), PAD.t + ph - y);
    });
  }
}
