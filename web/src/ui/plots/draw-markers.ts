// Event markers drawn on a time plot: a dashed line per event in its kind's colour and a
// numbered tag above it; crowded tags stack in rows, then collapse ("3–7").
import type uPlot from 'uplot';
import { textOn } from '../../lib/contrast';
import { layoutTags, type MarkerEvent } from '../../lib/markers';
import { kindColor, themeColors } from './axes';

export interface PlotMarker {
  t: number;
  /** text drawn beside the line (per-plot markers such as "rise", "settled") */
  label: string;
  kind: string;
}

export function drawMarkers(u: uPlot, events: MarkerEvent[], local: PlotMarker[], colors: ReturnType<typeof themeColors>): void {
  if (!events.length && !local.length) return;
  const ctx = u.ctx;
  const dpr = devicePixelRatio;
  const { left, top, width, height } = u.bbox;
  const xs = u.scales.x;
  if (xs.min == null || xs.max == null) return;
  ctx.save();
  ctx.textAlign = 'left';
  ctx.textBaseline = 'alphabetic';
  ctx.lineWidth = dpr;
  ctx.font = `700 ${12 * dpr}px system-ui, sans-serif`;
  const inRange = (t: number) => t >= xs.min! && t <= xs.max!;
  // per-plot markers (rise, settled): dotted lines, labels stacked under the event tags
  local.forEach((m, i) => {
    if (!inRange(m.t)) return;
    const x = u.valToPos(m.t, 'x', true);
    ctx.strokeStyle = kindColor(colors, m.kind);
    ctx.setLineDash([2 * dpr, 2 * dpr]);
    ctx.beginPath();
    ctx.moveTo(x, top);
    ctx.lineTo(x, top + height);
    ctx.stroke();
    ctx.fillStyle = kindColor(colors, m.kind);
    const w = ctx.measureText(m.label).width;
    const tx = Math.max(left + 2 * dpr, Math.min(x + 3 * dpr, left + width - w - 2 * dpr));
    ctx.fillText(m.label, tx, top + height - (6 + 14 * (local.length - 1 - i)) * dpr);
  });
  const items = events.filter((e) => inRange(e.t)).map((e) => ({ x: u.valToPos(e.t, 'x', true), n: e.n, kind: e.kind }));
  ctx.setLineDash([4 * dpr, 3 * dpr]);
  for (const it of items) {
    ctx.strokeStyle = kindColor(colors, it.kind);
    ctx.beginPath();
    ctx.moveTo(it.x, top);
    ctx.lineTo(it.x, top + height);
    ctx.stroke();
  }
  ctx.setLineDash([]);
  const pad = 3 * dpr;
  const rowH = 16 * dpr;
  const tags = layoutTags(items, 3, (l) => ctx.measureText(l).width + 2 * pad);
  for (const tag of tags) {
    const w = ctx.measureText(tag.label).width + 2 * pad;
    const x = Math.min(tag.x, left + width - w);
    const y = top + tag.row * (rowH + dpr);
    const bg = kindColor(colors, tag.kind);
    ctx.fillStyle = bg;
    ctx.fillRect(x, y, w, rowH);
    ctx.fillStyle = textOn(bg);
    ctx.fillText(tag.label, x + pad, y + rowH - 4 * dpr);
  }
  ctx.restore();
}
