// Which plots a run shows, derived from its channels (generic over channel groups, so new
// groups such as task-space channels get plots without special cases) and from the user's
// choices (plots hidden or added, joints overlaid, XY plots), stored per scenario/controller.
import type { Channel } from './types';

export const JOINT_COLORS = ['#4da3ff', '#ff8a3d', '#3ddc97', '#c77dff', '#ffd23d', '#ff5c8a', '#5ce1e6'];

export interface SeriesDef {
  channel: string;
  label: string;
  color: string;
  dash?: number[];
  width?: number;
}

export interface TimePlotDef {
  kind: 'time';
  id: string;
  title: string;
  unit: string;
  series: SeriesDef[];
  wide?: boolean;
  /** joint (1-based) of a per-joint plot of the error: rise/settling markers go there */
  errorJoint?: number;
}

export type Guide = { type: 'line'; slope: number; intercept: number; label: string } | { type: 'vline'; x: number; label: string } | { type: 'hline'; y: number; label: string };

export interface XYPlotDef {
  kind: 'xy';
  id: string;
  title: string;
  x: { channel: string; label: string; unit: string };
  y: { channel: string; label: string; unit: string };
  guides: Guide[];
  note?: string;
}

export type PlotDef = TimePlotDef | XYPlotDef;

export interface PlotChoice {
  /** one plot per quantity with every joint, instead of one per joint */
  overlay: boolean;
  /** ids of default plots the user removed */
  hidden: string[];
  /** plots the user made: a title and channels */
  custom: { id: string; channels: string[] }[];
  /** XY plots the user added */
  xy: { id: string; x: string; y: string }[];
  /** extra channels added to a default plot: plot id → channels */
  added: Record<string, string[]>;
  /** channels removed from a plot: plot id → channels */
  removed: Record<string, string[]>;
}

export const emptyChoice = (): PlotChoice => ({ overlay: false, hidden: [], custom: [], xy: [], added: {}, removed: {} });

type ChannelLike = Channel | string;
const nameOf = (c: ChannelLike) => (typeof c === 'string' ? c : c.name);

/** Joint count from channel names (q1, q2, ...). */
export function jointCount(channels: string[]): number {
  let n = 0;
  while (channels.includes(`q${n + 1}`)) n++;
  return n;
}

export function jointLabel(joints: string[] | undefined, i: number): string {
  const j = joints?.[i];
  return j && j !== `q${i + 1}` ? `${j} (q${i + 1})` : `joint ${i + 1}`;
}

/** Group of a channel: the server's, else inferred from the name (stored series carry names only). */
export function groupOf(meta: Map<string, Channel>, name: string): string {
  const g = meta.get(name)?.group;
  if (g) return g;
  if (name === 't') return 'time';
  const m = /^(q_true|dq_true|dqd|dq|qd|q|e|tau)\d+$/.exec(name);
  const alias: Record<string, string> = { qd: 'q_d', dqd: 'dq_d' };
  return m ? alias[m[1]] ?? m[1] : 'signal';
}

const PER_JOINT = ['q', 'e', 'tau'];
/** groups not plotted by default (the plot menu offers them) */
export const HIDDEN_GROUPS = new Set(['time', 'q_true', 'dq', 'dq_true', 'dqd', 'dq_d']);

export interface ChannelInfo {
  name: string;
  unit: string;
  group: string;
  description: string;
}

export function channelInfos(channels: ChannelLike[]): ChannelInfo[] {
  const meta = new Map<string, Channel>();
  for (const c of channels) if (typeof c !== 'string') meta.set(c.name, c);
  return channels.map((c) => {
    const n = nameOf(c);
    const m = meta.get(n);
    return { name: n, unit: m?.unit ?? '', group: groupOf(meta, n), description: m?.description ?? '' };
  });
}

function unitOf(infos: Map<string, ChannelInfo>, name: string, fb: string): string {
  return infos.get(name)?.unit || fb;
}

/** Default time plots: per joint q vs q_d, e, τ (or one of each with all joints overlaid), each other channel group, each internal-signal family. */
export function defaultPlots(channels: ChannelLike[], joints?: string[], overlay = false): TimePlotDef[] {
  const infos = channelInfos(channels);
  const byName = new Map(infos.map((i) => [i.name, i]));
  const names = infos.map((i) => i.name);
  const dof = jointCount(names);
  const defs: TimePlotDef[] = [];
  if (overlay && dof > 1) {
    const js = Array.from({ length: dof }, (_, i) => i + 1);
    defs.push({ kind: 'time', id: 'q', title: 'q vs q_d, every joint', unit: unitOf(byName, 'q1', 'rad'), series: js.flatMap((i) => [{ channel: `qd${i}`, label: `q_d${i}`, color: JOINT_COLORS[(i - 1) % 7], dash: [5, 4], width: 1.2 }, { channel: `q${i}`, label: `q${i}`, color: JOINT_COLORS[(i - 1) % 7] }]).filter((s) => byName.has(s.channel)) });
    defs.push({ kind: 'time', id: 'e', title: 'error e = q − q_d, every joint', unit: unitOf(byName, 'e1', 'rad'), series: js.filter((i) => byName.has(`e${i}`)).map((i) => ({ channel: `e${i}`, label: `e${i}`, color: JOINT_COLORS[(i - 1) % 7] })) });
    defs.push({ kind: 'time', id: 'tau', title: 'torque τ, every joint', unit: unitOf(byName, 'tau1', 'N·m'), series: js.filter((i) => byName.has(`tau${i}`)).map((i) => ({ channel: `tau${i}`, label: `τ${i}`, color: JOINT_COLORS[(i - 1) % 7] })) });
  } else {
    for (let i = 1; i <= dof; i++) {
      const jl = jointLabel(joints, i - 1);
      defs.push({ kind: 'time', id: `q${i}`, title: `${jl} · q vs q_d`, unit: unitOf(byName, `q${i}`, 'rad'), series: [{ channel: `qd${i}`, label: `q_d${i}`, color: 'var-ref', dash: [5, 4], width: 1.5 }, { channel: `q${i}`, label: `q${i}`, color: JOINT_COLORS[0] }].filter((s) => byName.has(s.channel)) });
      if (byName.has(`e${i}`)) defs.push({ kind: 'time', id: `e${i}`, title: `${jl} · error e = q − q_d`, unit: unitOf(byName, `e${i}`, 'rad'), series: [{ channel: `e${i}`, label: `e${i}`, color: '#ff5c8a' }], errorJoint: i });
      if (byName.has(`tau${i}`)) defs.push({ kind: 'time', id: `tau${i}`, title: `${jl} · torque τ`, unit: unitOf(byName, `tau${i}`, 'N·m'), series: [{ channel: `tau${i}`, label: `τ${i}`, color: '#3ddc97' }] });
    }
  }
  // other groups (e.g. task-space x, x_d, e_x, contact force): one plot per group
  const groups = new Map<string, ChannelInfo[]>();
  for (const c of infos) {
    if (HIDDEN_GROUPS.has(c.group) || c.group === 'signal' || (PER_JOINT.includes(c.group) && /\d+$/.test(c.name)) || c.group === 'qd' || c.group === 'q_d') continue;
    groups.set(c.group, [...(groups.get(c.group) ?? []), c]);
  }
  for (const [g, members] of groups)
    defs.push({ kind: 'time', id: `g-${g}`, title: members[0].description && members.length === 1 ? `${g} — ${members[0].description}` : g, unit: members[0].unit, series: members.map((m, k) => ({ channel: m.name, label: m.name, color: JOINT_COLORS[k % 7] })) });
  // controller internals: one plot per signal family (per-joint copies share a plot)
  const families = new Map<string, ChannelInfo[]>();
  const stripJoint = (d: string) => d.replace(/,?\s*joint\s*\d+\s*$/i, '').trim();
  for (const c of infos.filter((x) => x.group === 'signal')) {
    const base = c.name.replace(/_?\d+$/, '') || c.name;
    const desc = stripJoint(c.description);
    const key = desc ? `${desc}|${c.unit}` : `${base}|${c.unit}`;
    families.set(key, [...(families.get(key) ?? []), c]);
  }
  for (const members of families.values()) {
    const first = members[0];
    const base = members.length > 1 ? first.name.replace(/_?\d+$/, '') || first.name : first.name;
    const desc = stripJoint(first.description);
    defs.push({ kind: 'time', id: `sig-${base}`, title: `internal · ${base}${desc ? ' — ' + desc : ''}`, unit: first.unit, series: members.map((m, k) => ({ channel: m.name, label: m.name, color: JOINT_COLORS[k % 7] })), wide: families.size === 1 });
  }
  return defs;
}

/** Slope Λ of the controller's sliding line s = ė + Λe, when its parameters declare one. */
export function slidingSlope(params: { name: string; description: string }[], values: Record<string, number[]>, joint: number): number | null {
  const p = params.find((x) => /slope of the sliding surface s = ė \+ \S*e\b/i.test(x.description));
  if (!p) return null;
  const v = values[p.name];
  if (!v?.length) return null;
  const x = v[Math.min(joint - 1, v.length - 1)];
  return Number.isFinite(x) ? x : null;
}

/** Phase portrait (e, ė) of a joint, with the sliding line s = 0 when the controller has one. */
export function phasePortrait(joint: number, names: string[], slope: number | null, joints?: string[]): XYPlotDef | null {
  if (!names.includes(`e${joint}`)) return null;
  const de = names.includes(`dq${joint}`) && names.includes(`dqd${joint}`) ? `dq${joint}-dqd${joint}` : null;
  if (!de) return null;
  return {
    kind: 'xy',
    id: `phase${joint}`,
    title: `${jointLabel(joints, joint - 1)} · phase portrait (e, ė)`,
    x: { channel: `e${joint}`, label: `e${joint}`, unit: 'rad' },
    y: { channel: de, label: `ė${joint}`, unit: 'rad/s' },
    guides: slope !== null ? [{ type: 'line', slope: -slope, intercept: 0, label: 's = 0' }] : [],
    note: slope !== null ? undefined : 'This controller’s sliding surface is not a line in (e, ė).',
  };
}

/** Task-space path: the first two task-space position channels (x against z), when the run has them. */
export function taskPath(infos: ChannelInfo[], walls: { x?: number; z?: number }[] = []): XYPlotDef | null {
  const task = infos.filter((c) => /^(task|x)$/.test(c.group) && /^x_?\d$|^[xyz]$/.test(c.name));
  const xs = task.find((c) => /^(x_?1|x)$/.test(c.name));
  const zs = task.find((c) => /^(x_?3|z)$/.test(c.name));
  if (!xs || !zs) return null;
  const guides: Guide[] = [];
  for (const w of walls) {
    if (typeof w.x === 'number') guides.push({ type: 'vline', x: w.x, label: 'wall' });
    if (typeof w.z === 'number') guides.push({ type: 'hline', y: w.z, label: 'wall' });
  }
  return { kind: 'xy', id: 'task-path', title: 'task-space path (x, z)', x: { channel: xs.name, label: xs.name, unit: xs.unit || 'm' }, y: { channel: zs.name, label: zs.name, unit: zs.unit || 'm' }, guides };
}

/** The plots to show: defaults minus hidden ones, with channels added/removed, then custom and XY plots. */
export function applyChoice(defaults: TimePlotDef[], choice: PlotChoice, infos: ChannelInfo[], xyOf: (x: string, y: string, id: string) => XYPlotDef | null): PlotDef[] {
  const have = new Set(infos.map((i) => i.name));
  const unit = (n: string) => infos.find((i) => i.name === n)?.unit ?? '';
  const out: PlotDef[] = [];
  for (const d of defaults) {
    if (choice.hidden.includes(d.id)) continue;
    const removed = new Set(choice.removed[d.id] ?? []);
    const series = d.series.filter((s) => !removed.has(s.channel));
    for (const [k, ch] of (choice.added[d.id] ?? []).entries()) if (have.has(ch) && !series.some((s) => s.channel === ch)) series.push({ channel: ch, label: ch, color: JOINT_COLORS[(series.length + k) % 7] });
    out.push({ ...d, series });
  }
  for (const c of choice.custom) {
    const chans = c.channels.filter((x) => have.has(x) || /-/.test(x));
    if (!chans.length) continue;
    out.push({ kind: 'time', id: c.id, title: chans.join(', '), unit: unit(chans[0]), series: chans.map((ch, k) => ({ channel: ch, label: ch, color: JOINT_COLORS[k % 7] })) });
  }
  for (const x of choice.xy) {
    const d = xyOf(x.x, x.y, x.id);
    if (d) out.push(d);
  }
  return out;
}

/** Loads / saves the choice for one scenario and controller (localStorage). */
export function choiceKey(scenario: string, controller: string): string {
  return `rl-plots:${scenario}:${controller}`;
}

export function parseChoice(text: string | null): PlotChoice {
  const c = emptyChoice();
  if (!text) return c;
  try {
    const o = JSON.parse(text) as Partial<PlotChoice>;
    return { ...c, ...o, hidden: o.hidden ?? [], custom: o.custom ?? [], xy: o.xy ?? [], added: o.added ?? {}, removed: o.removed ?? {} };
  } catch {
    return c;
  }
}

/**
 * The plots of a run as the user chose them, with the XY plots the menu offers (phase portrait
 * per joint, the task-space path): what the live view shows.
 */
export function runPlots(channels: (Channel | string)[], joints: string[] | undefined, choice: PlotChoice, params: { name: string; description: string }[], values: Record<string, number[]>) {
  const infos = channelInfos(channels);
  const names = infos.map((i) => i.name);
  const defaults = defaultPlots(channels, joints, choice.overlay);
  const xyOf = (x: string, y: string, id: string): XYPlotDef | null => {
    const m = /^phase(\d+)$/.exec(id);
    if (m) return phasePortrait(Number(m[1]), names, slidingSlope(params, values, Number(m[1])), joints);
    if (id === 'task-path') return taskPath(infos);
    const ix = infos.find((i) => i.name === x);
    const iy = infos.find((i) => i.name === y);
    return { kind: 'xy', id, title: `${y} against ${x}`, x: { channel: x, label: x, unit: ix?.unit ?? '' }, y: { channel: y, label: y, unit: iy?.unit ?? '' }, guides: [] };
  };
  const shown = applyChoice(defaults, choice, infos, xyOf);
  const suggestions: { id: string; x: string; y: string; title: string }[] = [];
  for (let j = 1; names.includes(`q${j}`); j++) if (phasePortrait(j, names, null, joints)) suggestions.push({ id: `phase${j}`, x: `e${j}`, y: `dq${j}-dqd${j}`, title: `phase portrait, joint ${j}` });
  const tp = taskPath(infos);
  if (tp) suggestions.push({ id: tp.id, x: tp.x.channel, y: tp.y.channel, title: tp.title });
  return { defaults, shown, infos, suggestions };
}
