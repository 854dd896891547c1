// A group of plots over one data worker: uPlot time plots with x axes in sync (shared range,
// cursor sync), drag to zoom, shift+drag / shift+wheel to pan, ctrl+wheel to zoom,
// double-click to reset, event markers; XY plots. One request to the worker per animation
// frame at most (only while something changed), drawn on the next frame; plots scrolled out of
// sight are skipped until they come back.
import uPlot from 'uplot';
import type { MarkerEvent } from '../../lib/markers';
import type { PlotDef, TimePlotDef, XYPlotDef } from '../../lib/plotdefs';
import type { PlotData, XYData } from '../../lib/store';
import { fmtValue, paddedRange } from '../../lib/ticks';
import { h } from '../dom';
import { axes, themeColors } from './axes';
import { drawMarkers, type PlotMarker } from './draw-markers';
import { DataSource, type FrameReply } from './source';
import { XYPlot } from './xy';

let groupSeq = 0;

interface TimeEntry {
  def: TimePlotDef;
  u: uPlot;
  cell: HTMLElement;
  span: number;
  visible: boolean;
  /** has had data and scales (uPlot cannot redraw before) */
  drawn: boolean;
  legendAt: number;
}

export class PlotGroup {
  readonly root: HTMLElement;
  readonly source = new DataSource();
  private time: TimeEntry[] = [];
  private xy: { plot: XYPlot; visible: boolean }[] = [];
  private events: MarkerEvent[] = [];
  private local = new Map<string, PlotMarker[]>();
  private domain: [number, number] = [0, 1];
  private view: [number, number] | null = null;
  private applying = false;
  private dirty = true;
  private inflight = false;
  private pending: FrameReply | null = null;
  private lastVersion = -1;
  private frames = 0;
  private fpsT0 = performance.now();
  fps = 0;
  samples = 0;
  tLast = 0;
  thinned = false;
  /** keep asking the worker every frame (live stream) */
  streaming = false;
  private range: [number, number] = [0, 1];
  private lastDrawAt = 0;
  private lastDrawMs = 0;
  private readonly syncKey = `rl-${++groupSeq}`;
  private ro: ResizeObserver;
  private io: IntersectionObserver;
  private plotHeight: number;
  private readonly baseHeight: number;
  private colors = themeColors();
  onDraw: (() => void) | null = null;
  /** channels read at the replay time (or the latest sample) with every frame, for the arm view */
  probe: { channels: string[]; t: number | null } | null = null;
  onProbe: ((p: { t: number; values: number[] }) => void) | null = null;
  /** the replay time: a line on every time plot (null: none) */
  private cursorT: number | null = null;
  onViewChange: ((view: [number, number] | null) => void) | null = null;
  private reportedView = 'null';

  constructor(root: HTMLElement, plotHeight = 150) {
    this.root = root;
    this.plotHeight = plotHeight;
    this.baseHeight = plotHeight;
    this.root.tabIndex = 0;
    this.root.setAttribute('aria-label', 'Plots. Keys: left/right pan, plus/minus zoom, 0 reset.');
    this.root.addEventListener('keydown', (e) => this.onKey(e));
    this.ro = new ResizeObserver(() => this.resize());
    this.ro.observe(this.root);
    this.io = new IntersectionObserver((entries) => {
      for (const en of entries) {
        const t = this.time.find((p) => p.cell === en.target);
        if (t) t.visible = en.isIntersecting;
        const x = this.xy.find((p) => p.plot.cell === en.target);
        if (x) x.visible = en.isIntersecting;
      }
      this.dirty = true;
    });
    const loop = () => {
      requestAnimationFrame(loop);
      this.tick();
    };
    requestAnimationFrame(loop);
  }

  setDefs(defs: PlotDef[]): void {
    const colors = themeColors();
    const n = defs.filter((d) => d.kind === 'time').length;
    const height = n > 10 ? this.baseHeight - 30 : this.baseHeight;
    // Time plots whose definition, colours and height stay are kept as they are: adding or
    // removing one plot does not rebuild the others (each new uPlot lays the page out again).
    const reusable = new Map<string, TimeEntry[]>();
    if (JSON.stringify(colors) === JSON.stringify(this.colors) && height === this.plotHeight)
      for (const p of this.time) {
        const key = JSON.stringify(p.def);
        reusable.set(key, [...(reusable.get(key) ?? []), p]);
      }
    const kept = new Set<TimeEntry>();
    const cells: HTMLElement[] = [];
    const time: TimeEntry[] = [];
    const xy: { plot: XYPlot; visible: boolean }[] = [];
    this.colors = colors;
    this.plotHeight = height;
    for (const x of this.xy) this.io.unobserve(x.plot.cell);
    for (const d of defs) {
      if (d.kind === 'time') {
        const old = reusable.get(JSON.stringify(d))?.shift();
        const entry = old ?? this.makePlot(d as TimePlotDef);
        if (old) kept.add(old);
        time.push(entry);
        cells.push(entry.cell);
      } else {
        const p = new XYPlot(d as XYPlotDef, this.plotHeight);
        this.root.appendChild(p.cell);
        p.setWidth(p.cell.clientWidth - 8 || 300);
        xy.push({ plot: p, visible: true });
        this.io.observe(p.cell);
        cells.push(p.cell);
      }
    }
    for (const p of this.time)
      if (!kept.has(p)) {
        this.io.unobserve(p.cell);
        p.u.destroy();
      }
    this.time = time;
    this.xy = xy;
    this.root.replaceChildren(...cells);
    // A kept plot may have moved, or been laid out while its view was hidden: its pointer
    // geometry is measured again on the next pointer event.
    for (const p of kept) p.u.syncRect(true);
    this.dirty = true;
  }

  /** Clears the plots and the view (a new run). */
  reset(): void {
    this.view = null;
    this.samples = 0;
    this.tLast = 0;
    this.events = [];
    this.local.clear();
    this.root.dataset.samples = '0';
    this.dirty = true;
  }

  rebuild(defs: PlotDef[]): void {
    const v = this.view;
    this.setDefs(defs);
    this.view = v;
  }

  get plotIds(): string[] {
    return [...this.time.map((p) => p.def.id), ...this.xy.map((p) => p.plot.def.id)];
  }

  setEvents(m: MarkerEvent[]): void {
    this.events = m.slice();
    this.root.dataset.markers = m.map((e) => `${e.n}:${e.kind}`).join(' ');
    this.redrawOnly();
  }

  setLocalMarkers(m: Map<string, PlotMarker[]>): void {
    this.local = m;
    for (const p of this.time) p.cell.dataset.localMarkers = (m.get(p.def.id) ?? []).map((x) => x.label).join('|');
    this.redrawOnly();
  }

  private redrawOnly(): void {
    for (const p of this.time) if (p.drawn) p.u.redraw(false, false);
  }

  /** The channels read at the replay time with each frame (the arm view's), or none; read at once. */
  setProbe(channels: string[]): void {
    this.probe = channels.length ? { channels, t: this.cursorT } : null;
    this.dirty = true;
  }

  /** The replay time: drawn as a line on the plots, and where the probe reads. */
  setCursor(t: number | null): void {
    this.cursorT = t;
    this.root.dataset.cursor = t === null ? '' : String(t);
    if (this.probe) this.probe.t = t;
    this.dirty = true;
    this.redrawOnly();
  }

  setDomain(x0: number, x1: number): void {
    this.domain = [x0, x1];
    this.dirty = true;
  }

  resetZoom(): void {
    this.view = null;
    this.dirty = true;
  }

  invalidate(): void {
    this.dirty = true;
  }

  private makePlot(def: TimePlotDef): TimeEntry {
    const cell = h('div', { class: def.wide ? 'plot wide' : 'plot', 'data-plot': def.id, 'data-kind': 'time' }, h('div', { class: 'plot-title' }, def.title, def.unit ? h('span', { class: 'unit' }, ` [${def.unit}]`) : null));
    this.root.appendChild(cell);
    const c = this.colors;
    const entry = { def, cell, span: 1, visible: true, drawn: false, legendAt: 0 } as unknown as TimeEntry;
    const opts: uPlot.Options = {
      width: Math.max(160, cell.clientWidth - 8 || 300),
      height: this.plotHeight,
      pxAlign: false,
      cursor: { sync: { key: this.syncKey, setSeries: false }, drag: { x: true, y: false, setScale: true }, points: { size: 5 } },
      legend: { show: true, live: true },
      scales: { x: { time: false, auto: false }, y: { auto: false } },
      axes: axes(c),
      series: [
        { label: 't', value: (_u, v) => (v == null ? '—' : `${fmtValue(v, this.range[1] - this.range[0])} s`) },
        ...def.series.map((s) => ({
          label: s.label,
          stroke: s.color === 'var-ref' ? c.ref : s.color,
          width: s.width ?? 1.25,
          dash: s.dash,
          points: { show: false },
          value: (_u: uPlot, v: number | null) => fmtValue(v, entry.span),
        })),
      ],
      hooks: {
        setScale: [
          (u, key) => {
            if (key !== 'x' || this.applying) return;
            const mn = u.scales.x.min;
            const mx = u.scales.x.max;
            if (mn != null && mx != null && mx > mn) {
              this.view = [mn, mx];
              this.dirty = true;
            }
          },
        ],
        draw: [(u) => drawMarkers(u, this.events, [...(this.local.get(def.id) ?? []), ...(this.cursorT !== null ? [{ t: this.cursorT, label: `replay ${this.cursorT.toFixed(2)} s`, kind: 'cursor' }] : [])], this.colors)],
      },
    };
    const empty = [new Float64Array(0), ...def.series.map(() => new Float64Array(0))] as unknown as uPlot.AlignedData;
    this.applying = true;
    try {
      entry.u = new uPlot(opts, empty, cell);
    } finally {
      this.applying = false;
    }
    this.attachPanZoom(entry.u);
    this.io.observe(cell);
    return entry;
  }

  private attachPanZoom(u: uPlot): void {
    const over = u.over;
    const parent = over.parentElement!;
    parent.addEventListener(
      'mousedown',
      (e: MouseEvent) => {
        if (!e.shiftKey || e.button !== 0) return;
        e.stopPropagation();
        e.preventDefault();
        const [a, b] = this.range;
        const x0 = e.clientX;
        const pxPerUnit = u.bbox.width / devicePixelRatio / (b - a);
        const move = (ev: MouseEvent) => {
          const d = (ev.clientX - x0) / pxPerUnit;
          this.view = [a - d, b - d];
          this.dirty = true;
        };
        const up = () => {
          window.removeEventListener('mousemove', move);
          window.removeEventListener('mouseup', up);
        };
        window.addEventListener('mousemove', move);
        window.addEventListener('mouseup', up);
      },
      true,
    );
    parent.addEventListener(
      'dblclick',
      (e) => {
        e.stopPropagation();
        this.resetZoom();
      },
      true,
    );
    over.addEventListener(
      'wheel',
      (e: WheelEvent) => {
        if (!(e.ctrlKey || e.altKey || e.shiftKey || e.metaKey)) return;
        e.preventDefault();
        const [a, b] = this.range;
        const span = b - a;
        if (e.shiftKey && !e.ctrlKey) {
          const d = (Math.sign(e.deltaY || e.deltaX) * span) / 10;
          this.view = [a + d, b + d];
        } else {
          const rect = over.getBoundingClientRect();
          const f = Math.min(1, Math.max(0, (e.clientX - rect.left) / rect.width));
          const c = a + f * span;
          const k = e.deltaY > 0 ? 1.25 : 0.8;
          this.view = [c - (c - a) * k, c + (b - c) * k];
        }
        this.dirty = true;
      },
      { passive: false },
    );
  }

  private onKey(e: KeyboardEvent): void {
    if (e.target !== this.root) return;
    const [a, b] = this.range;
    const span = b - a;
    let v: [number, number] | null = null;
    if (e.key === 'ArrowLeft') v = [a - span / 10, b - span / 10];
    else if (e.key === 'ArrowRight') v = [a + span / 10, b + span / 10];
    else if (e.key === '+' || e.key === '=') v = [a + span / 4, b - span / 4];
    else if (e.key === '-') v = [a - span / 2, b + span / 2];
    else if (e.key === '0') {
      this.resetZoom();
      e.preventDefault();
      return;
    }
    if (v) {
      this.view = v;
      this.dirty = true;
      e.preventDefault();
    }
  }

  private resize(): void {
    this.applying = true;
    try {
      for (const p of this.time) {
        const w = Math.max(160, p.cell.clientWidth - 8);
        if (Math.abs(w - p.u.width) > 1) p.u.setSize({ width: w, height: this.plotHeight });
      }
      for (const x of this.xy) x.plot.setWidth(x.plot.cell.clientWidth - 8);
    } finally {
      this.applying = false;
    }
    this.dirty = true;
  }

  private tick(): void {
    if (this.pending) {
      const f = this.pending;
      this.pending = null;
      this.draw(f);
    }
    const changed = this.dirty || this.source.version !== this.lastVersion || this.streaming;
    if (!changed || this.inflight || this.time.length + this.xy.length === 0) return;
    // an expensive draw is followed by idle frames, so drawing never takes over the main thread
    const now = performance.now();
    // while streaming: at most 30 redraws a second (each canvas is repainted in software here)
    if (this.streaming && !this.dirty && (now - this.lastDrawAt < this.lastDrawMs * 2.5 || now - this.lastDrawAt < 30)) return;
    this.dirty = false;
    this.lastVersion = this.source.version;
    const vk = JSON.stringify(this.view);
    if (vk !== this.reportedView) {
      this.reportedView = vk;
      this.onViewChange?.(this.view ? [this.view[0], this.view[1]] : null);
    }
    this.inflight = true;
    const plots = this.time
      .filter((p) => p.visible)
      .map((p) => ({ key: p.def.id, channels: p.def.series.map((s) => s.channel), buckets: Math.max(50, Math.floor(p.u.bbox.width / devicePixelRatio || p.u.width)) }));
    const xy = this.xy
      .filter((p) => p.visible)
      .flatMap((p) => {
        const d = p.plot.def;
        const path = { key: d.id, x: d.x.channel, y: d.y.channel, maxPoints: 3000 };
        // the reference path (x_d against z_d) of a task-space path, drawn dashed
        return d.ref ? [path, { key: `${d.id}#ref`, x: d.ref.x, y: d.ref.y, maxPoints: 1500 }] : [path];
      });
    this.source
      .frame(this.view, this.domain, plots, xy, this.probe ?? undefined)
      .then((f) => {
        this.pending = f;
      })
      .finally(() => {
        this.inflight = false;
      });
  }

  private draw(f: FrameReply): void {
    const t0 = performance.now();
    const [a, b] = f.range;
    this.range = [a, b];
    this.samples = f.samples;
    this.tLast = f.tLast;
    this.thinned = f.thinned;
    this.root.dataset.xmin = String(a);
    this.root.dataset.xmax = String(b);
    const byKey = new Map<string, PlotData>(f.plots.map((p) => [p.key, p]));
    this.applying = true;
    try {
      for (const p of this.time) {
        const d = byKey.get(p.def.id);
        if (!d) continue;
        const [lo, hi] = paddedRange(d.lo, d.hi);
        p.span = hi - lo;
        p.u.batch(() => {
          p.u.setData([d.x, ...d.ys] as unknown as uPlot.AlignedData, false);
          p.u.setScale('x', { min: a, max: b });
          p.u.setScale('y', { min: lo, max: hi });
        });
        p.drawn = true;
        // the legend reads the latest values (a scope read-out), 4 times a second while streaming
        if (!(p.u.cursor.left != null && p.u.cursor.left >= 0) && d.x.length > 0 && (!this.streaming || t0 - p.legendAt > 250)) {
          p.legendAt = t0;
          let last = d.x.length - 1;
          while (last > 0 && d.x[last] > b) last--;
          p.u.setLegend({ idx: last });
        }
      }
    } finally {
      this.applying = false;
    }
    const xyKey = new Map<string, XYData>(f.xy.map((p) => [p.key, p]));
    for (const x of this.xy) if (xyKey.has(x.plot.def.id)) x.plot.draw(xyKey.get(x.plot.def.id), xyKey.get(`${x.plot.def.id}#ref`));
    if (f.probe && this.onProbe) this.onProbe(f.probe);
    const ms = performance.now() - t0;
    this.lastDrawAt = performance.now();
    this.lastDrawMs = ms;
    this.frames++;
    const now = performance.now();
    if (now - this.fpsT0 >= 1000) {
      this.fps = Math.round((this.frames * 1000) / (now - this.fpsT0));
      this.frames = 0;
      this.fpsT0 = now;
    }
    this.root.dataset.samples = String(f.samples);
    this.root.dataset.drawMs = ms.toFixed(1);
    this.onDraw?.();
  }
}
