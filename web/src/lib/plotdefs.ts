// Which plots a run shows, derived from its channels (generic over channel groups, so new
// groups such as task-space channels get plots without special cases) and from the user's
// choices (plots hidden or added, joints overlaid, XY plots), stored per scenario/controller.
import type { Channel, Wall } from './types';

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
  /** task-space axis (1-based) of a per-axis plot of the task error */
  errorAxis?: number;
}

/** Guide lines of an XY plot; `solid` shades the side of a wall where the solid is. */
export type Guide =
  | { type: 'line'; slope: number; intercept: number; label: string; solid?: 'above' | 'below' }
  | { type: 'vline'; x: number; label: string; solid?: 'left' | 'right' }
  | { type: 'hline'; y: number; label: string; solid?: 'above' | 'below' };

export interface XYPlotDef {
  kind: 'xy';
  id: string;
  title: string;
  x: { channel: string; label: string; unit: string };
  y: { channel: string; label: string; unit: string };
  /** a second path drawn dashed: the reference (x_d against z_d) */
  ref?: { x: string; y: string; label: string };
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
  const m = /^(q_true|dq_true|dqd|dq|qd|q|e|tau|xd|x|ex|f)\d+$/.exec(name);
  const alias: Record<string, string> = { qd: 'q_d', dqd: 'dq_d', xd: 'x_d', ex: 'e_x', f: 'force' };
  return m ? alias[m[1]] ?? m[1] : 'signal';
}

const PER_JOINT = ['q', 'e', 'tau'];
/** task-space channel groups, per axis: x (tool position), x_d, e_x = x − x_d, the contact force */
const PER_AXIS = ['x', 'x_d', 'e_x', 'force'];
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

/** Axis count from channel names (x1, x2, ... of the task-space group x). */
export function axisCount(infos: ChannelInfo[]): number {
  let n = 0;
  while (infos.some((c) => c.name === `x${n + 1}` && c.group === 'x')) n++;
  return n;
}

export function axisLabel(axes: string[] | undefined, i: number): string {
  return `${axes?.[i] ?? ['x', 'y', 'z'][i] ?? `axis ${i + 1}`} axis`;
}

/**
 * Task-space plots of a task run: per axis the tool position x against x_d, the task error
 * e_x = x − x_d (m) and the contact force (N); with overlay one plot of each for every axis.
 */
export function taskPlots(infos: ChannelInfo[], axes?: string[], overlay = false): TimePlotDef[] {
  const byName = new Map(infos.map((i) => [i.name, i]));
  const n = axisCount(infos);
  const defs: TimePlotDef[] = [];
  const an = (i: number) => axes?.[i - 1] ?? ['x', 'y', 'z'][i - 1] ?? String(i);
  if (overlay && n > 1) {
    const is = Array.from({ length: n }, (_, i) => i + 1);
    defs.push({ kind: 'time', id: 'task-x', title: 'tool position x vs x_d, every axis', unit: unitOf(byName, 'x1', 'm'), series: is.flatMap((i) => [{ channel: `xd${i}`, label: `${an(i)}_d`, color: JOINT_COLORS[(i - 1) % 7], dash: [5, 4], width: 1.2 }, { channel: `x${i}`, label: an(i), color: JOINT_COLORS[(i - 1) % 7] }]).filter((s) => byName.has(s.channel)) });
    defs.push({ kind: 'time', id: 'task-ex', title: 'task error e_x = x − x_d, every axis', unit: unitOf(byName, 'ex1', 'm'), series: is.filter((i) => byName.has(`ex${i}`)).map((i) => ({ channel: `ex${i}`, label: `e_${an(i)}`, color: JOINT_COLORS[(i - 1) % 7] })) });
    defs.push({ kind: 'time', id: 'task-f', title: 'contact force F, every axis', unit: unitOf(byName, 'f1', 'N'), series: is.filter((i) => byName.has(`f${i}`)).map((i) => ({ channel: `f${i}`, label: `F_${an(i)}`, color: JOINT_COLORS[(i - 1) % 7] })) });
    return defs.filter((d) => d.series.length);
  }
  for (let i = 1; i <= n; i++) {
    const al = axisLabel(axes, i - 1);
    defs.push({ kind: 'time', id: `task-x${i}`, title: `${al} · tool position ${an(i)} vs ${an(i)}_d`, unit: unitOf(byName, `x${i}`, 'm'), series: [{ channel: `xd${i}`, label: `${an(i)}_d`, color: 'var-ref', dash: [5, 4], width: 1.5 }, { channel: `x${i}`, label: an(i), color: JOINT_COLORS[0] }].filter((s) => byName.has(s.channel)) });
    if (byName.has(`ex${i}`)) defs.push({ kind: 'time', id: `task-ex${i}`, title: `${al} · task error e_${an(i)} = ${an(i)} − ${an(i)}_d`, unit: unitOf(byName, `ex${i}`, 'm'), series: [{ channel: `ex${i}`, label: `e_${an(i)}`, color: '#ff5c8a' }], errorAxis: i });
    if (byName.has(`f${i}`)) defs.push({ kind: 'time', id: `task-f${i}`, title: `${al} · contact force F_${an(i)}`, unit: unitOf(byName, `f${i}`, 'N'), series: [{ channel: `f${i}`, label: `F_${an(i)}`, color: '#ffd23d' }] });
  }
  return defs;
}

/** Default time plots: the task-space plots of a task run first, then per joint q vs q_d, e, τ (or one of each with all joints overlaid), each other channel group, each internal-signal family. */
export function defaultPlots(channels: ChannelLike[], joints?: string[], overlay = false, axes?: string[]): TimePlotDef[] {
  const infos = channelInfos(channels);
  const byName = new Map(infos.map((i) => [i.name, i]));
  const names = infos.map((i) => i.name);
  const dof = jointCount(names);
  const defs: TimePlotDef[] = taskPlots(infos, axes, overlay);
  const taskNames = new Set(axisCount(infos) ? infos.filter((c) => PER_AXIS.includes(c.group) && /\d+$/.test(c.name)).map((c) => c.name) : []);
  if (overlay && dof > 1) {
    const js = Array.from({ length: dof }, (_, i) => i + 1);
    defs.push({ kind: 'time', id: 'q', title: 'q vs q_d, every joint', unit: unitOf(byName, 'q1', 'rad'), series: js.flatMap((i) => [{ channel: `qd${i}`, label: `q_d${i}`, color: JOINT_COLORS[(i - 1) % 7], dash: [5, 4], width: 1.2 }, { channel: `q${i}`, label: `q${i}`, color: JOINT_COLORS[(i - 1) % 7] }]).filter((s) => byName.has(s.channel)) });
    defs.push({ kind: 'time', id: 'e', title: 'error e = q − q_d, every joint', unit: unitOf(byName, 'e1', 'rad'), series: js.filter((i) => byName.has(`e${i}`)).map((i) => ({ channel: `e${i}`, label: `e${i}`, color: JOINT_COLORS[(i - 1) % 7] })) });
    defs.push({ kind: 'time', id: 'tau', title: 'torque τ, every joint', unit: unitOf(byName, 'tau1', 'N·m'), series: js.filter((i) => byName.has(`tau${i}`)).map((i) => ({ channel: `tau${i}`, label: `τ${i}`, color: JOINT_COLORS[(i - 1) % 7] })) });
  } else {
    for (let i = 1; i <= dof; i++) {
      const jl = jointLabel(joints, i - 1);
      defs.push({ kind: 'time', id: `q${i}`, title: byName.has(`qd${i}`) ? `${jl} · q vs q_d` : `${jl} · q`, unit: unitOf(byName, `q${i}`, 'rad'), series: [{ channel: `qd${i}`, label: `q_d${i}`, color: 'var-ref', dash: [5, 4], width: 1.5 }, { channel: `q${i}`, label: `q${i}`, color: JOINT_COLORS[0] }].filter((s) => byName.has(s.channel)) });
      if (byName.has(`e${i}`)) defs.push({ kind: 'time', id: `e${i}`, title: `${jl} · error e = q − q_d`, unit: unitOf(byName, `e${i}`, 'rad'), series: [{ channel: `e${i}`, label: `e${i}`, color: '#ff5c8a' }], errorJoint: i });
      if (byName.has(`tau${i}`)) defs.push({ kind: 'time', id: `tau${i}`, title: `${jl} · torque τ`, unit: unitOf(byName, `tau${i}`, 'N·m'), series: [{ channel: `tau${i}`, label: `τ${i}`, color: '#3ddc97' }] });
    }
  }
  for (let k = defs.length - 1; k >= 0; k--) if (!defs[k].series.length) defs.splice(k, 1);
  // other groups (e.g. task-space x, x_d, e_x, contact force): one plot per group
  const groups = new Map<string, ChannelInfo[]>();
  for (const c of infos) {
    if (HIDDEN_GROUPS.has(c.group) || c.group === 'signal' || (PER_JOINT.includes(c.group) && /\d+$/.test(c.name)) || c.group === 'qd' || c.group === 'q_d' || taskNames.has(c.name)) continue;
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

/**
 * Guides of contact walls in the (x, z) plane: a wall whose normal lies in that plane is the
 * line n_x x + n_z z = n·p, the solid on the side its normal points away from. Walls whose
 * normal has a y component cut the plane along a line that moves with y: they are left out.
 */
export function wallGuides(walls: Wall[]): Guide[] {
  const out: Guide[] = [];
  const tiny = 1e-9;
  for (const w of walls) {
    const [nx, ny, nz] = w.normal;
    if (Math.abs(ny) > tiny) continue;
    const d = nx * w.point[0] + ny * w.point[1] + nz * w.point[2];
    const label = `${w.name || 'wall'} (${fmtStiffness(w.stiffness)})`;
    if (Math.abs(nz) <= tiny) out.push({ type: 'vline', x: d / nx, label, solid: nx > 0 ? 'left' : 'right' });
    else if (Math.abs(nx) <= tiny) out.push({ type: 'hline', y: d / nz, label, solid: nz > 0 ? 'below' : 'above' });
    else out.push({ type: 'line', slope: -nx / nz, intercept: d / nz, label, solid: nz > 0 ? 'below' : 'above' });
  }
  return out;
}

function fmtStiffness(k: number): string {
  return `${k.toLocaleString('en-US')} N/m`;
}

/** Task-space path: the tool's x against its z, with x_d against z_d dashed and the walls, when the run has task-space channels. */
export function taskPath(infos: ChannelInfo[], walls: Wall[] = [], axes?: string[]): XYPlotDef | null {
  const have = (n: string) => infos.some((c) => c.name === n);
  if (!have('x1') || !have('x3') || axisCount(infos) < 3) return null;
  const a = (i: number) => axes?.[i] ?? ['x', 'y', 'z'][i];
  const unit = infos.find((c) => c.name === 'x1')?.unit || 'm';
  return {
    kind: 'xy',
    id: 'task-path',
    title: `task-space path (${a(0)}, ${a(2)})`,
    x: { channel: 'x1', label: a(0), unit },
    y: { channel: 'x3', label: a(2), unit },
    ref: have('xd1') && have('xd3') ? { x: 'xd1', y: 'xd3', label: `${a(0)}_d, ${a(2)}_d` } : undefined,
    guides: wallGuides(walls),
  };
}

/** The choice before the user made one: a task run also shows its task-space path. */
export function defaultChoice(channels: (Channel | string)[]): PlotChoice {
  const c = emptyChoice();
  const tp = taskPath(channelInfos(channels));
  if (tp) c.xy.push({ id: tp.id, x: tp.x.channel, y: tp.y.channel });
  return c;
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
export function runPlots(channels: (Channel | string)[], joints: string[] | undefined, choice: PlotChoice, params: { name: string; description: string }[], values: Record<string, number[]>, task: { axes?: string[]; walls?: Wall[] } = {}) {
  const infos = channelInfos(channels);
  const names = infos.map((i) => i.name);
  const defaults = defaultPlots(channels, joints, choice.overlay, task.axes);
  const xyOf = (x: string, y: string, id: string): XYPlotDef | null => {
    const m = /^phase(\d+)$/.exec(id);
    if (m) return phasePortrait(Number(m[1]), names, slidingSlope(params, values, Number(m[1])), joints);
    if (id === 'task-path') return taskPath(infos, task.walls, task.axes);
    const ix = infos.find((i) => i.name === x);
    const iy = infos.find((i) => i.name === y);
    return { kind: 'xy', id, title: `${y} against ${x}`, x: { channel: x, label: x, unit: ix?.unit ?? '' }, y: { channel: y, label: y, unit: iy?.unit ?? '' }, guides: [] };
  };
  const shown = applyChoice(defaults, choice, infos, xyOf);
  const suggestions: { id: string; x: string; y: string; title: string }[] = [];
  for (let j = 1; names.includes(`q${j}`); j++) if (phasePortrait(j, names, null, joints)) suggestions.push({ id: `phase${j}`, x: `e${j}`, y: `dq${j}-dqd${j}`, title: `phase portrait, joint ${j}` });
  const tp = taskPath(infos, task.walls, task.axes);
  if (tp) suggestions.push({ id: tp.id, x: tp.x.channel, y: tp.y.channel, title: tp.title });
  return { defaults, shown, infos, suggestions, initial: defaultChoice(channels) };
}
