// uPlot axis options with readable ticks (lib/ticks) and the theme's colours.
import type uPlot from 'uplot';
import { niceTicks, tickLabels } from '../../lib/ticks';

export function themeColors() {
  const cs = getComputedStyle(document.documentElement);
  const v = (n: string, fb: string) => cs.getPropertyValue(n).trim() || fb;
  return {
    axis: v('--plot-axis', '#8b93a1'),
    grid: v('--plot-grid', 'rgba(127,127,127,.15)'),
    ref: v('--plot-ref', '#b0b8c4'),
    fg: v('--fg', '#dbe2ea'),
    panel: v('--panel', '#181e27'),
    kinds: {
      gain: v('--plot-marker', '#e0a030'),
      plant: v('--plot-plant', '#c77dff'),
      safety: v('--bad', '#ff5c6c'),
      metric: v('--plot-metric', '#3ddc97'),
      cursor: v('--fg', '#dbe2ea'),
      mixed: v('--fg', '#dbe2ea'),
    } as Record<string, string>,
  };
}

export function kindColor(c: ReturnType<typeof themeColors>, kind: string): string {
  return c.kinds[kind] ?? c.kinds.safety;
}

const splits = (_u: uPlot, _i: number, lo: number, hi: number) => niceTicks(lo, hi, 5);
const splitsX = (u: uPlot, _i: number, lo: number, hi: number) => niceTicks(lo, hi, Math.max(3, Math.floor(u.bbox.width / devicePixelRatio / 90)));
/** Tick labels; the y axis' labels are also kept on the plot (data-yticks) for tests and screen readers. */
const values = (u: uPlot, v: number[], axisIdx: number) => {
  const l = tickLabels(v);
  const cell = u.root.parentElement;
  if (cell) cell.dataset[axisIdx === 0 ? 'xticks' : 'yticks'] = l.join('|');
  return l;
};

export function axes(c: ReturnType<typeof themeColors>): uPlot.Axis[] {
  const font = '12px system-ui, sans-serif';
  const common = { stroke: c.axis, grid: { stroke: c.grid, width: 1 }, ticks: { stroke: c.grid, width: 1, size: 4 }, font, values };
  return [
    { ...common, splits: splitsX, size: 30 },
    {
      ...common,
      splits,
      size: (_u: uPlot, vals: string[] | null) => Math.max(36, 12 + 7 * Math.max(0, ...(vals ?? []).map((s) => s.length))),
    },
  ];
}
