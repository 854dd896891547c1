// The set-up column of the live view: the experiment, the controller entry of the preset
// (a preset may list one controller more than once with different gains — ch3-impedance's
// variable and constant c2 — each entry a "variant" of its own), the gains, the stability
// conditions and the run options, folded away on phones.
import { initialValues, type ParamValues } from '../../lib/schema';
import type { ControllerInfo, RunDetail, Scenario, ScenarioController } from '../../lib/types';
import { clear, h } from '../dom';
import { body, ConditionsPanel } from './conditions';
import { ParamsForm } from './params';
import { RunOptions, scenarioInfo } from './setup';

/** One choice of the controller menu: a preset entry (its variant key) or, without entries, a controller. */
export interface ControllerChoice {
  key: string;
  id: string;
  label: string;
  /** the variant key sent with a run ("" for a controller the preset does not list) */
  variant: string;
  params?: Record<string, number | number[]>;
}

export function controllerChoices(s: Scenario, all: ControllerInfo[]): ControllerChoice[] {
  if (!s.controllers?.length) return all.map((c) => ({ key: c.id, id: c.id, label: c.name, variant: '' }));
  return s.controllers.map((c: ScenarioController) => ({ key: c.variant || c.id, id: c.id, label: c.label || all.find((x) => x.id === c.id)?.name || c.id, variant: c.variant || '', params: c.params }));
}

/** The menu entry a stored run ran from: its variant, else the first entry of its controller. */
export function choiceOfRun(choices: ControllerChoice[], d: { controller: string; variant?: string }): ControllerChoice | undefined {
  return choices.find((c) => d.variant && c.variant === d.variant && c.id === d.controller) ?? choices.find((c) => c.id === d.controller);
}

export class SetupPanel {
  readonly el: HTMLElement;
  readonly toggle: HTMLButtonElement;
  readonly params = new ParamsForm();
  readonly conds = new ConditionsPanel();
  readonly options = new RunOptions();
  readonly scenarioSel = h('select', { id: 'scenario', 'data-testid': 'scenario' });
  readonly controllerSel = h('select', { id: 'controller', 'data-testid': 'controller' });
  private scenarioInfoEl = h('div', { class: 'scenario-info' });
  private controllerInfo = h('div', { class: 'controller-info' });
  scenarios: Scenario[] = [];
  controllers = new Map<string, ControllerInfo>();
  scenario: Scenario | null = null;
  controller: ControllerInfo | null = null;
  choice: ControllerChoice | null = null;
  private choices: ControllerChoice[] = [];

  constructor() {
    this.toggle = h('button', { type: 'button', class: 'btn setup-toggle', id: 'setup-toggle', 'aria-expanded': 'true', 'aria-controls': 'setup' }, 'Set-up ▾');
    this.el = h(
      'aside',
      { class: 'setup', id: 'setup', 'aria-label': 'Run set-up' },
      h('section', { class: 'card' }, h('label', { for: 'scenario', class: 'sec-title' }, 'Experiment'), this.scenarioSel, this.scenarioInfoEl),
      h('section', { class: 'card' }, h('label', { for: 'controller', class: 'sec-title' }, 'Controller'), this.controllerSel, this.controllerInfo),
      h('section', { class: 'card' }, h('h2', { class: 'sec-title' }, 'Gains'), this.params.el),
      h('section', { class: 'card', id: 'conditions-card' }, h('h2', { class: 'sec-title' }, 'Stability conditions ', this.conds.summary), this.conds.el),
      this.options.el,
      this.conds.sticky,
    );
    this.toggle.addEventListener('click', () => {
      const collapsed = this.el.classList.toggle('collapsed');
      this.toggle.setAttribute('aria-expanded', String(!collapsed));
      this.toggle.textContent = collapsed ? 'Set-up ▸' : 'Set-up ▾';
    });
    this.scenarioSel.addEventListener('change', () => this.selectScenario(this.scenarioSel.value));
    this.controllerSel.addEventListener('change', () => this.selectChoice(this.controllerSel.value));
  }

  setCatalogue(scenarios: Scenario[], controllers: ControllerInfo[]): void {
    this.scenarios = scenarios;
    this.controllers = new Map(controllers.map((c) => [c.id, c]));
    clear(this.scenarioSel, scenarios.map((s) => h('option', { value: s.id }, `${s.id} — ${s.title}`)));
    if (!scenarios.length) clear(this.scenarioInfoEl, h('p', { class: 'empty' }, 'The server has no scenarios.'));
    else this.selectScenario(scenarios[0].id);
  }

  showError(message: string): void {
    clear(this.scenarioInfoEl, h('p', { class: 'error' }, message));
  }

  /** Selects an experiment; `entry` picks the controller entry (a run's controller and variant), `params` its gains. */
  selectScenario(id: string, entry?: { controller: string; variant?: string }, params?: Record<string, number[]>): void {
    const s = this.scenarios.find((x) => x.id === id) ?? null;
    this.scenario = s;
    this.scenarioSel.value = id;
    if (!s) return;
    this.options.durationIn.value = String(s.duration);
    clear(this.scenarioInfoEl, scenarioInfo(s));
    this.choices = controllerChoices(s, [...this.controllers.values()]);
    clear(this.controllerSel, this.choices.map((c) => h('option', { value: c.key, 'data-controller': c.id, 'data-variant': c.variant }, `${c.id} — ${c.label}`)));
    const pick = (entry && choiceOfRun(this.choices, entry)) ?? this.choices[0];
    if (pick) this.selectChoice(pick.key, params);
    else clear(this.params.el, h('p', { class: 'empty' }, 'This scenario lists no controllers.'));
  }

  /** Selects a controller entry by its menu key (variant key or controller id). */
  selectChoice(key: string, params?: Record<string, number[]>): void {
    const ch = this.choices.find((c) => c.key === key) ?? this.choices[0];
    if (!ch || !this.scenario) return;
    this.choice = ch;
    const c = this.controllers.get(ch.id) ?? { id: ch.id, name: ch.label, params: [], signals: [] };
    this.controller = c;
    this.controllerSel.value = ch.key;
    const values = initialValues(c.params, this.scenario.dof, ch.params, params);
    clear(this.controllerInfo, c.law ? h('p', { class: 'law' }, c.law) : null);
    this.params.render(c.params, this.scenario.dof, this.scenario.joints ?? [], values);
    this.conds.schedule.cancel();
    void this.conds.evaluate();
  }

  /** The gains of the selected preset entry, to tell "the thesis's gains". */
  preset(): { values: ParamValues; label: string } | null {
    const s = this.scenario;
    const c = this.controller;
    const ch = this.choice;
    if (!s || !c || !ch?.params) return null;
    return { values: initialValues(c.params, s.dof, ch.params), label: ch.label || c.id };
  }

  /** Hands the conditions panel what the form shows. */
  condContext(): void {
    if (!this.scenario || !this.controller) return;
    const preset = this.preset();
    this.conds.setContext({ scenario: this.scenario.id, controller: this.controller.id, specs: this.controller.params, values: this.params.current, invalid: this.params.state.blockReason(), preset: preset?.values ?? null, presetLabel: preset?.label ?? '' });
  }

  /** What a run started now asks for: experiment, controller, its preset entry and the gains on screen. */
  request(): { scenario: string; controller: string; variant?: string; params: Record<string, number | number[]> } | null {
    if (!this.scenario || !this.controller) return null;
    const req: { scenario: string; controller: string; variant?: string; params: Record<string, number | number[]> } = { scenario: this.scenario.id, controller: this.controller.id, params: body(this.controller.params, this.params.current) };
    if (this.choice?.variant) req.variant = this.choice.variant;
    return req;
  }

  /** Shows what a stored run ran with: experiment, controller entry, starting gains and options. */
  loadFrom(d: RunDetail): void {
    if (this.scenarios.some((s) => s.id === d.scenario)) this.selectScenario(d.scenario, d, d.params);
    this.options.fill(d);
  }

  lock(running: boolean): void {
    this.params.lock(running);
    this.options.running = running;
    this.options.sync();
    for (const el of [this.scenarioSel, this.controllerSel]) el.disabled = running;
  }
}
