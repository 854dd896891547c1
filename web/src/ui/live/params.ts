// The parameter form: one field per controller parameter (slider + number box per joint, an
// "all joints" box). What is on screen is what runs: a box in error is recorded in the form
// state (Start and live changes are blocked with the reason) and never silently replaced by
// the last valid value. One change per user action: a slider commits when it is released
// (keyboard steps are merged), a box on Enter or when it loses focus.
import { formatPerJoint, parsePerJoint } from '../../lib/perjoint';
import { FormState, parseField } from '../../lib/formstate';
import { plainWords } from '../../lib/plain';
import { buildForm, fromSlider, isLocked, toSlider, type FieldModel, type ParamValues } from '../../lib/schema';
import type { ParamSpec } from '../../lib/types';
import { clear, debounce, h } from '../dom';

interface Box {
  slider: HTMLInputElement;
  number: HTMLInputElement;
  where: string;
}

export class ParamsForm {
  readonly el = h('div', { class: 'params', id: 'params' });
  readonly state = new FormState();
  private specs: ParamSpec[] = [];
  private values: ParamValues = {};
  private boxes = new Map<string, Box[]>();
  private msgs = new Map<string, HTMLElement>();
  private lockables: { field: FieldModel; els: HTMLElement[] }[] = [];
  /** a committed change of one parameter (one user action) */
  onCommit: (name: string, next: number[], prev: number[]) => void = () => {};
  /** the validity of the form changed (a box went into or out of error) */
  onValidity: () => void = () => {};

  get current(): ParamValues {
    return Object.fromEntries(Object.entries(this.values).map(([k, v]) => [k, v.slice()]));
  }

  spec(name: string): ParamSpec | undefined {
    return this.specs.find((s) => s.name === name);
  }

  render(specs: ParamSpec[], dof: number, joints: string[], values: ParamValues): void {
    this.specs = specs;
    this.values = Object.fromEntries(Object.entries(values).map(([k, v]) => [k, v.slice()]));
    this.boxes.clear();
    this.msgs.clear();
    this.lockables = [];
    this.state.clear();
    if (specs.length === 0) {
      clear(this.el, h('p', { class: 'empty' }, 'This controller has no parameters.'));
      this.onValidity();
      return;
    }
    const form = buildForm(specs, dof, joints, this.values);
    clear(this.el, form.map((f) => this.field(f, specs.find((p) => p.name === f.name)!)));
    this.onValidity();
  }

  /** Sets values from outside (nearest gains, a stored run) as one change per parameter. */
  setValues(values: ParamValues, commit: boolean): void {
    for (const [name, v] of Object.entries(values)) {
      const bx = this.boxes.get(name);
      const prev = this.values[name]?.slice() ?? [];
      if (!bx) continue;
      v.forEach((x, i) => {
        if (!bx[i]) return;
        bx[i].number.value = String(x);
        const f = this.lockables.find((l) => l.field.name === name)?.field;
        if (f) bx[i].slider.value = String(toSlider(f.scale, x));
        this.state.set(name, i, bx[i].where, null);
        bx[i].number.removeAttribute('aria-invalid');
      });
      this.showMsg(name);
      this.values[name] = v.slice();
      if (commit && prev.some((x, i) => x !== v[i])) this.onCommit(name, v.slice(), prev);
    }
    this.onValidity();
  }

  /** Puts a parameter's boxes back to `values` (a live change the user cancelled). */
  revert(name: string, values: number[]): void {
    this.setValues({ [name]: values }, false);
  }

  /**
   * Reads every box as it is on screen (a value typed but not yet committed counts) and
   * commits what differs. Returns false when a box is in error.
   */
  syncFromBoxes(): boolean {
    for (const [name, bx] of this.boxes) {
      const spec = this.spec(name)!;
      const next = this.values[name].slice();
      bx.forEach((b, i) => {
        const r = parseField(spec, b.number.value, b.where);
        if ('error' in r) this.mark(name, i, r.error);
        else {
          this.mark(name, i, null);
          next[i] = r.value;
        }
      });
      if (next.some((x, i) => x !== this.values[name][i]) && this.state.list().every((s) => s.name !== name)) {
        const prev = this.values[name];
        this.values[name] = next;
        this.onCommit(name, next.slice(), prev.slice());
      }
    }
    this.onValidity();
    return this.state.valid;
  }

  lock(running: boolean): void {
    for (const l of this.lockables) for (const e of l.els) (e as HTMLInputElement).disabled = isLocked(l.field, running);
  }

  private mark(name: string, i: number, error: string | null): void {
    const b = this.boxes.get(name)?.[i];
    if (!b) return;
    this.state.set(name, i, b.where, error);
    if (error) b.number.setAttribute('aria-invalid', 'true');
    else b.number.removeAttribute('aria-invalid');
    this.showMsg(name);
  }

  private showMsg(name: string): void {
    const msg = this.msgs.get(name);
    if (!msg) return;
    msg.textContent = this.state
      .list()
      .filter((s) => s.name === name)
      .map((s) => s.message)
      .join(' ');
  }

  private field(f: FieldModel, spec: ParamSpec): HTMLElement {
    const rows: HTMLElement[] = [];
    const boxes: Box[] = [];
    const lockEls: HTMLElement[] = [];
    const msgId = `err-${f.name}`;
    const msg = h('div', { class: 'field-error', id: msgId, role: 'alert' });
    this.msgs.set(f.name, msg);
    const commitOne = (i: number) => {
      const b = boxes[i];
      const r = parseField(spec, b.number.value, b.where);
      if ('error' in r) {
        this.mark(f.name, i, r.error);
        this.onValidity();
        return;
      }
      this.mark(f.name, i, null);
      b.slider.value = String(toSlider(f.scale, r.value));
      const prev = this.values[f.name].slice();
      if (prev[i] === r.value) {
        this.onValidity();
        return;
      }
      const next = prev.slice();
      next[i] = r.value;
      this.values[f.name] = next;
      this.onValidity();
      this.onCommit(f.name, next.slice(), prev);
    };
    f.inputs.forEach((inp, i) => {
      const id = `p-${inp.key}`;
      const where = f.shape === 'per_joint' ? `${f.name} (${inp.label})` : f.name;
      const slider = h('input', { type: 'range', min: '0', max: '1000', step: '1', value: String(toSlider(f.scale, inp.value)), 'aria-label': `${f.name} ${inp.label} slider`, tabIndex: -1, 'data-slider': f.name, 'data-index': String(i) });
      const number = h('input', {
        type: 'text',
        inputMode: 'decimal',
        id,
        value: String(inp.value),
        'data-param': f.name,
        'data-index': String(i),
        class: 'num-in',
        'aria-describedby': msgId,
        'aria-label': `${f.symbol}${f.symbol !== f.name ? ` (${f.name})` : ''}${f.shape === 'per_joint' ? `, ${inp.label}` : ''}${f.unit ? `, ${f.unit}` : ''}, range ${f.rangeText}`,
      });
      const sliderCommit = debounce(() => commitOne(i), 250);
      slider.addEventListener('input', () => {
        const raw = fromSlider(f.scale, Number(slider.value));
        number.value = String(f.integer ? Math.round(raw) : raw);
        this.mark(f.name, i, null);
      });
      // "change" fires once when a drag ends (and per key step: merged by the debounce)
      slider.addEventListener('change', () => sliderCommit());
      slider.addEventListener('pointerup', () => sliderCommit.flush());
      number.addEventListener('input', () => {
        const r = parseField(spec, number.value, where);
        this.mark(f.name, i, 'error' in r ? r.error : null);
        this.onValidity();
      });
      number.addEventListener('change', () => commitOne(i));
      number.addEventListener('keydown', (e) => {
        if (e.key === 'Enter' && !e.ctrlKey && !e.metaKey) commitOne(i);
      });
      boxes.push({ slider, number, where });
      lockEls.push(slider, number);
      rows.push(h('div', { class: 'param-row' }, h('label', { for: id, class: 'joint' }, inp.label), slider, number));
    });
    if (f.shape === 'per_joint' && f.inputs.length > 1) {
      const all = h('input', { type: 'text', class: 'all-in', placeholder: 'all: 5 or 5, 7', 'aria-label': `${f.name}: all joints (one value, or one per joint)`, 'data-all': f.name });
      all.addEventListener('change', () => {
        const r = parsePerJoint(all.value, f.inputs.length);
        if (!r.ok) {
          msg.textContent = `${f.name}: ${r.error}`;
          return;
        }
        for (const v of r.values) {
          const e = parseField(spec, String(v), f.name);
          if ('error' in e) {
            msg.textContent = e.error;
            return;
          }
        }
        const prev = this.values[f.name].slice();
        r.values.forEach((v, i) => {
          boxes[i].number.value = String(v);
          boxes[i].slider.value = String(toSlider(f.scale, v));
          this.mark(f.name, i, null);
        });
        all.value = formatPerJoint(r.values);
        this.values[f.name] = r.values.slice();
        this.onValidity();
        if (prev.some((x, i) => x !== r.values[i])) this.onCommit(f.name, r.values.slice(), prev);
      });
      lockEls.push(all);
      rows.push(h('div', { class: 'param-row all' }, h('span', { class: 'joint' }, 'all'), all));
    }
    this.boxes.set(f.name, boxes);
    const eq = plainWords(f.equation);
    const el = h(
      'div',
      { class: `param${f.tunable ? '' : ' not-tunable'}`, 'data-field': f.name },
      h(
        'div',
        { class: 'param-head' },
        h('span', { class: 'sym', title: f.name }, f.symbol),
        f.symbol !== f.name ? h('span', { class: 'pname' }, f.name) : null,
        h('span', { class: 'unit' }, f.unit || '—'),
        h('span', { class: 'range', title: 'allowed range' }, f.rangeText),
        eq ? h('span', { class: 'eq', title: 'equation in the thesis' }, eq) : null,
        f.tunable ? h('span', { class: 'tun', title: 'Can be changed while a run goes on' }, 'live') : h('span', { class: 'lock', title: 'Cannot change during a run' }, 'fixed during run'),
      ),
      rows,
      f.description ? h('p', { class: 'desc' }, plainWords(f.description)) : null,
      msg,
    );
    this.lockables.push({ field: f, els: lockEls });
    return el;
  }
}
