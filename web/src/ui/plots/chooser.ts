// The plot menu: which plots show, which signals each one draws, joints overlaid or apart,
// plots of the user's own, and XY plots (phase portraits, task-space path, any pair).
import { emptyChoice, type ChannelInfo, type PlotChoice, type PlotDef, type TimePlotDef } from '../../lib/plotdefs';
import { clear, h } from '../dom';

export interface ChooserInput {
  defaults: TimePlotDef[];
  shown: PlotDef[];
  channels: ChannelInfo[];
  /** XY suggestions: phase portraits, the task-space path */
  suggestions: { id: string; x: string; y: string; title: string }[];
}

export class PlotChooser {
  readonly button = h('button', { type: 'button', class: 'btn btn-sm', id: 'plots-menu-btn', 'aria-expanded': 'false', 'aria-controls': 'plots-menu' }, '☰ Plots');
  readonly panel = h('div', { class: 'plots-menu card', id: 'plots-menu', hidden: true, role: 'group', 'aria-label': 'Choose plots' });
  private choice: PlotChoice = emptyChoice();
  private input: ChooserInput | null = null;
  onChange: (c: PlotChoice) => void = () => {};

  constructor() {
    this.button.addEventListener('click', () => {
      this.panel.hidden = !this.panel.hidden;
      this.button.setAttribute('aria-expanded', String(!this.panel.hidden));
      if (!this.panel.hidden) this.render();
    });
  }

  set(choice: PlotChoice, input: ChooserInput): void {
    this.choice = structuredClone(choice);
    this.input = input;
    if (!this.panel.hidden) this.render();
  }

  private emit(): void {
    this.onChange(structuredClone(this.choice));
  }

  private channelSelect(id: string, label: string): HTMLSelectElement {
    const groups = new Map<string, ChannelInfo[]>();
    for (const c of this.input?.channels ?? []) if (c.group !== 'time') groups.set(c.group, [...(groups.get(c.group) ?? []), c]);
    return h(
      'select',
      { id, 'aria-label': label },
      [...groups].map(([g, cs]) => h('optgroup', { label: g }, cs.map((c) => h('option', { value: c.name }, c.description ? `${c.name} — ${c.description}` : c.name)))),
    );
  }

  render(): void {
    const inp = this.input;
    if (!inp) return;
    const ch = this.choice;
    const overlay = h('input', { type: 'checkbox', id: 'overlay-joints', checked: ch.overlay });
    overlay.addEventListener('change', () => {
      ch.overlay = overlay.checked;
      this.emit();
    });
    const rows = inp.shown.map((d) => {
      const remove = h('button', { type: 'button', class: 'btn btn-sm btn-danger-ghost', 'data-remove-plot': d.id, 'aria-label': `Remove the plot ${d.title}` }, 'remove');
      remove.addEventListener('click', () => {
        if (inp.defaults.some((x) => x.id === d.id)) ch.hidden.push(d.id);
        ch.custom = ch.custom.filter((c) => c.id !== d.id);
        ch.xy = ch.xy.filter((c) => c.id !== d.id);
        this.emit();
      });
      const series =
        d.kind === 'time'
          ? d.series.map((s) => {
              const x = h('button', { type: 'button', class: 'chip', 'data-remove-series': `${d.id}:${s.channel}`, 'aria-label': `Remove ${s.label} from ${d.title}` }, s.label, ' ✕');
              x.addEventListener('click', () => {
                if (ch.custom.some((c) => c.id === d.id)) ch.custom = ch.custom.map((c) => (c.id === d.id ? { ...c, channels: c.channels.filter((n) => n !== s.channel) } : c));
                else if ((ch.added[d.id] ?? []).includes(s.channel)) ch.added[d.id] = ch.added[d.id].filter((n) => n !== s.channel);
                else ch.removed[d.id] = [...(ch.removed[d.id] ?? []), s.channel];
                this.emit();
              });
              return x;
            })
          : [h('span', { class: 'muted' }, `${d.y.label} against ${d.x.label}`)];
      let add: HTMLElement | null = null;
      if (d.kind === 'time') {
        const sel = this.channelSelect(`add-to-${d.id}`, `Signal to add to ${d.title}`);
        const btn = h('button', { type: 'button', class: 'btn btn-sm', 'data-add-series': d.id }, 'add');
        btn.addEventListener('click', () => {
          const name = sel.value;
          if (ch.custom.some((c) => c.id === d.id)) ch.custom = ch.custom.map((c) => (c.id === d.id ? { ...c, channels: [...c.channels, name] } : c));
          else {
            ch.removed[d.id] = (ch.removed[d.id] ?? []).filter((n) => n !== name);
            if (!d.series.some((s) => s.channel === name)) ch.added[d.id] = [...(ch.added[d.id] ?? []), name];
          }
          this.emit();
        });
        add = h('span', { class: 'add-series' }, sel, btn);
      }
      return h('li', { 'data-plot-row': d.id }, h('div', { class: 'plot-row-head' }, h('strong', null, d.title), remove), h('div', { class: 'chips' }, series, add));
    });
    const hidden = inp.defaults.filter((d) => ch.hidden.includes(d.id));
    const restore = hidden.map((d) => {
      const b = h('button', { type: 'button', class: 'btn btn-sm', 'data-restore-plot': d.id }, `+ ${d.title}`);
      b.addEventListener('click', () => {
        ch.hidden = ch.hidden.filter((x) => x !== d.id);
        this.emit();
      });
      return b;
    });
    const newSel = this.channelSelect('new-plot-channel', 'Signal for a new plot');
    const newBtn = h('button', { type: 'button', class: 'btn btn-sm', id: 'new-plot' }, 'add a plot of it');
    newBtn.addEventListener('click', () => {
      ch.custom.push({ id: `custom-${Date.now().toString(36)}`, channels: [newSel.value] });
      this.emit();
    });
    const sugg = inp.suggestions
      .filter((s) => !ch.xy.some((x) => x.id === s.id))
      .map((s) => {
        const b = h('button', { type: 'button', class: 'btn btn-sm', 'data-add-xy': s.id }, `+ ${s.title}`);
        b.addEventListener('click', () => {
          ch.xy.push({ id: s.id, x: s.x, y: s.y });
          this.emit();
        });
        return b;
      });
    const xSel = this.channelSelect('xy-x', 'XY plot: horizontal axis');
    const ySel = this.channelSelect('xy-y', 'XY plot: vertical axis');
    const xyBtn = h('button', { type: 'button', class: 'btn btn-sm', id: 'add-xy' }, 'add XY plot');
    xyBtn.addEventListener('click', () => {
      ch.xy.push({ id: `xy-${xSel.value}-${ySel.value}`, x: xSel.value, y: ySel.value });
      this.emit();
    });
    const reset = h('button', { type: 'button', class: 'btn btn-sm', id: 'plots-reset' }, 'back to the default plots');
    reset.addEventListener('click', () => {
      this.choice = emptyChoice();
      this.emit();
    });
    clear(
      this.panel,
      h('label', { class: 'check' }, overlay, ' overlay the joints (one plot per quantity)'),
      h('ul', { class: 'plot-rows' }, rows),
      restore.length ? h('div', { class: 'chips' }, h('span', { class: 'muted' }, 'removed: '), restore) : null,
      h('div', { class: 'add-row' }, h('span', null, 'New plot: '), newSel, newBtn),
      sugg.length ? h('div', { class: 'chips' }, h('span', { class: 'muted' }, 'XY plots: '), sugg) : null,
      h('div', { class: 'add-row' }, h('span', null, 'XY: '), ySel, h('span', null, ' against '), xSel, xyBtn),
      reset,
    );
  }
}
