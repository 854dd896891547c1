// The live view: set-up (scenario, controller, gains, conditions, run options) beside the run
// (plots, events legend, metrics), under the run bar. A run streams through the data worker;
// a stored run is drawn from its series the same way.
import { api, wsUrl } from '../../api';
import { ApiError, errorMessage } from '../../lib/errors';
import { markerEvents, metricMarkers, plantChanges } from '../../lib/markers';
import { runRefusal, sentence, type HardwareSession } from '../../lib/session';
import { session } from '../../app/session';
import { choiceKey, parseChoice, runPlots, type PlotChoice } from '../../lib/plotdefs';
import { runAgainNote, runAgainRequest, simBesideRequest, type StartBody } from '../../lib/runagain';
import { navigate } from '../../app/router';
import type { ParamValues } from '../../lib/schema';
import type { Channel, ConditionsResult, ControllerInfo, JointMetrics, RunDetail, RunEvent, RunSummary, Scenario } from '../../lib/types';
import { exportLinks, metricsTable } from '../common';
import { clear, h, toast } from '../dom';
import { confirmLiveChange, confirmStart } from './dialogs';
import { ArmView } from '../arm/armview';
import { PlotChooser } from '../plots/chooser';
import { PlotGroup } from '../plots/group';
import { RunBar } from '../runbar';
import { body } from './conditions';
import { EventList } from './eventlist';
import { SetupPanel } from './setuppanel';

interface RunState {
  id: number;
  summary: RunSummary | null;
  detail: RunDetail | null;
  status: string;
  live: boolean;
  events: RunEvent[];
  metrics: JointMetrics[] | null;
  duration: number;
  t: number;
  joints: string[];
  channels: Channel[] | string[];
  cause: string;
  ideal: boolean;
  decimated: boolean;
}

export class LiveView {
  readonly el: HTMLElement;
  readonly runbar = new RunBar();
  private setup = new SetupPanel();
  private params = this.setup.params;
  private conds = this.setup.conds;
  private options = this.setup.options;
  private run: RunState | null = null;
  /** gains in force on the server for the live run, and their conditions */
  private applied: ParamValues = {};
  private appliedConds: ConditionsResult | null = null;
  private plots: PlotGroup;
  private chooser = new PlotChooser();
  private choice: PlotChoice = parseChoice(null);
  private eventList = new EventList();
  private arm = new ArmView();
  private armScenario = '';
  private plotsEl = h('div', { class: 'plots', id: 'plots', 'data-samples': '0' });
  private toolsEl = h('div', { class: 'run-tools' });
  private emptyEl = h('div', { class: 'empty-state' }, h('h2', null, 'No run on screen'), h('p', null, 'Pick a scenario and a controller, adjust the gains, then press Start. Past runs open from History.'));
  private metricsEl = h('div', { id: 'metrics' });
  private lastReadout = 0;

  constructor() {
    this.plots = new PlotGroup(this.plotsEl);
    this.plots.onDraw = () => this.updateReadout();
    this.plots.onViewChange = (v) => this.refine(v);
    this.plots.onProbe = (p) => this.arm.update(p.values);
    this.arm.onReplay = (t) => this.plots.setCursor(t);
    const main = h(
      'section',
      { class: 'run', 'aria-label': 'Run' },
      this.toolsEl,
      this.chooser.panel,
      this.arm.el,
      this.emptyEl,
      this.plotsEl,
      h('div', { class: 'bottom' }, h('section', { class: 'card' }, h('h2', { class: 'sec-title' }, 'Events ', h('span', { class: 'muted' }, '(numbers as on the plots)')), this.eventList.el), h('section', { class: 'card grow' }, h('h2', { class: 'sec-title' }, 'Metrics'), this.metricsEl)),
    );
    this.el = h('div', { class: 'view live', id: 'view-live' }, this.runbar.el, this.setup.toggle, h('div', { class: 'live-body' }, this.setup.el, main));
    this.runbar.onStart = () => void this.start();
    this.runbar.onStop = () => void this.stop();
    this.runbar.onRunAgain = () => void this.runAgain();
    this.runbar.onSimBeside = () => void this.simBeside();
    this.runbar.bindKeys(() => !this.el.hidden);
    this.params.onValidity = () => this.onValidity();
    this.params.onCommit = (name, next, prev) => void this.onCommit(name, next, prev);
    this.conds.onUse = (v) => this.params.setValues(v, true);
    this.conds.busy = () => this.isRunning;
    this.chooser.onChange = (c) => {
      this.choice = c;
      if (this.run) localStorage.setItem(choiceKey(this.run.summary?.scenario ?? this.setup.scenario?.id ?? '', this.run.summary?.controller ?? this.setup.controller?.id ?? ''), JSON.stringify(c));
      this.applyPlots();
      this.chooser.render();
    };
    this.renderRun();
  }

  async init(): Promise<void> {
    try {
      const [sc, ct] = await Promise.all([api.scenarios(), api.controllers()]);
      this.setup.setCatalogue(sc, ct);
    } catch (e) {
      toast(errorMessage(e, 'Loading scenarios and controllers'), 'error');
      this.setup.showError(errorMessage(e));
    }
  }

  get scenarioList(): Scenario[] {
    return this.setup.scenarios;
  }
  get controllerList(): ControllerInfo[] {
    return [...this.setup.controllers.values()];
  }
  /** Puts a gain set in the run set-up (the study page's "use these gains"). */
  useGains(scenario: string, controller: string, params: Record<string, number[]>): void {
    this.setup.selectScenario(scenario, { controller }, params);
  }

  get isRunning(): boolean {
    return !!this.run?.live && this.run.status === 'running';
  }

  onTheme(): void {
    this.applyPlots();
  }

  /** The hardware session of the strip: whether this user may drive the arm now, and why not. */
  setHardwareSession(s: HardwareSession | null): void {
    const refusal = s && !s.you.drive.allowed ? sentence(s.you.drive.reason ?? 'You may not drive the arm now.') : null;
    if (refusal === this.options.driveRefusal) return;
    this.options.driveRefusal = refusal;
    this.options.sync();
    this.renderBar();
  }

  setHardwarePresent(present: boolean): void {
    if (present === this.options.hardwarePresent) return;
    this.options.setHardware(present);
    this.renderBar();
  }

  // ---------- set-up ----------

  private condContext(): void {
    this.setup.condContext();
  }

  private onValidity(): void {
    this.condContext();
    if (!this.params.state.valid) void this.conds.evaluate();
    this.renderBar();
  }

  /** One committed change: re-evaluated at once; during a run, applied after a guardrail check. */
  private async onCommit(name: string, next: number[], prev: number[]): Promise<void> {
    this.condContext();
    const spec = this.params.spec(name);
    if (!(this.isRunning && spec?.tunable)) {
      this.conds.schedule();
      return;
    }
    const run = this.run!;
    const candidate = { ...this.applied, [name]: next };
    let r: ConditionsResult | null = null;
    try {
      r = await this.conds.check(candidate);
    } catch (e) {
      toast(errorMessage(e, 'Checking the stability conditions'), 'error');
    }
    const before = new Set((this.appliedConds?.conditions ?? []).filter((c) => c.holds).map((c) => c.id));
    const broken = (r?.conditions ?? []).filter((c) => !c.holds && before.has(c.id));
    if (broken.length) {
      const ok = await confirmLiveChange(name, next, broken);
      if (!ok) {
        this.params.revert(name, this.applied[name] ?? prev);
        this.condContext();
        void this.conds.evaluate();
        return;
      }
    }
    if (this.run !== run || !this.isRunning) return;
    try {
      await api.patch(run.id, { [name]: body([spec], { [name]: next })[name] });
      this.applied = candidate;
      this.appliedConds = r;
    } catch (e) {
      if (e instanceof ApiError && e.code === 'not_running') {
        // the run ended meanwhile: the value stays in the set-up for the next run
        toast(`Run ${run.id} has ended; ${name} = ${next.join(', ')} is kept for the next run.`, 'info');
        void api.run(run.id).then((d) => this.fill(d));
      } else {
        toast(errorMessage(e, `Changing ${name}`), 'error');
        this.params.revert(name, this.applied[name] ?? prev);
      }
    }
    this.condContext();
    void this.conds.evaluate();
  }

  // ---------- runs ----------

  private confirmConditions(cond: ConditionsResult | null): Promise<boolean> {
    return confirmStart(cond);
  }

  private async start(): Promise<void> {
    const sc = this.setup.scenario;
    if (!sc || !this.setup.controller || this.isRunning) return;
    if (!this.params.syncFromBoxes()) return void toast(`Cannot start: ${this.params.state.blockReason()}`, 'error');
    const o = this.options.read(sc.duration);
    if (!o.ok) return void toast(o.error, 'error');
    this.conds.schedule.cancel();
    this.condContext();
    const cond = await this.conds.evaluate();
    if (this.conds.error) return void toast(`Cannot start: ${this.conds.error}`, 'error');
    if (!(await this.confirmConditions(cond))) return;
    const req: StartBody = { ...this.setup.request()!, ...o.req };
    await this.launch(req, cond);
  }

  private async launch(req: StartBody, cond: ConditionsResult | null): Promise<void> {
    this.runbar.startBtn.disabled = true;
    this.conds.cancelNearest();
    try {
      const { id } = await api.start(req);
      this.applied = this.params.current;
      this.appliedConds = cond;
      this.attachLive(id, req.duration ?? this.setup.scenario?.duration ?? 1, !!req.ideal);
      history.replaceState(null, '', `#/run/${id}`);
    } catch (e) {
      toast(errorMessage(e, 'Starting the run'), 'error');
    }
    this.renderBar();
  }

  /** Repeats the run on screen exactly: its starting gains and the gain changes made during it, duration, mode, speed, seed and backend. */
  private async runAgain(): Promise<void> {
    const d = this.run?.detail;
    if (!d || this.isRunning) return;
    const req = runAgainRequest(d);
    const note = runAgainNote(d);
    this.setup.loadFrom(d);
    if (note) toast(note, 'info');
    this.condContext();
    const cond = await this.conds.evaluate();
    if (!(await this.confirmConditions(cond))) return;
    await this.launch(req, cond);
  }

  /** Sim beside real: the hardware run's experiment in simulation, then both overlaid in Compare. */
  private async simBeside(): Promise<void> {
    const d = this.run?.detail;
    if (!d || d.backend !== 'hardware') return;
    this.runbar.simBtn.disabled = true;
    try {
      const { id } = await api.start(simBesideRequest(d));
      toast(`Simulating run ${d.id} as run ${id}…`, 'info');
      for (let i = 0; i < 600; i++) {
        const s = await api.run(id);
        if (s.status !== 'running' && s.stored !== false) break;
        await new Promise((r) => setTimeout(r, 200));
      }
      navigate(`#/compare?ids=${d.id},${id}`);
    } catch (e) {
      toast(errorMessage(e, 'Simulating beside the hardware run'), 'error');
    } finally {
      this.runbar.simBtn.disabled = false;
    }
  }

  private async stop(): Promise<void> {
    const run = this.run;
    if (!run) return;
    this.runbar.stopBtn.disabled = true;
    try {
      await api.stop(run.id);
    } catch (e) {
      toast(errorMessage(e, 'Stopping the run'), 'error');
      this.renderBar();
    }
  }

  private newRun(id: number, d: Partial<RunDetail>, live: boolean): RunState {
    return { id, summary: (d as RunSummary) ?? null, detail: null, status: d.status ?? 'running', live, events: d.events ?? [], metrics: d.metrics ?? null, duration: d.duration ?? 1, t: d.t ?? 0, joints: d.joints ?? this.setup.scenario?.joints ?? [], channels: d.channels ?? [], cause: d.end?.cause ?? '', ideal: d.ideal === true, decimated: false };
  }

  async open(id: number): Promise<void> {
    if (this.run?.id === id) {
      // the run on screen: reopening restores its set-up (what it ran with)
      if (!this.isRunning) {
        const run = this.run;
        try {
          const d = run.detail ?? (await api.run(id));
          if (this.run !== run) return;
          this.fill(d);
          if (d.status !== 'running') this.setup.loadFrom(d);
        } catch (e) {
          toast(errorMessage(e, `Opening run ${id}`), 'error');
        }
      }
      return;
    }
    let d: RunDetail;
    try {
      d = await api.run(id);
    } catch (e) {
      return void toast(errorMessage(e, `Opening run ${id}`), 'error');
    }
    if (d.status === 'running') {
      if (this.setup.scenarios.some((x) => x.id === d.scenario)) this.setup.selectScenario(d.scenario, d, d.params_now ?? d.params);
      this.attachLive(id, d.duration, d.ideal === true);
      this.applied = this.params.current;
      this.appliedConds = this.conds.result;
      this.fill(d);
      return;
    }
    this.run = { ...this.newRun(id, d, false), detail: d, summary: d };
    this.plots.streaming = false;
    this.plots.reset();
    this.setup.loadFrom(d);
    this.applyPlots();
    this.renderRun();
    const names = (d.channels ?? []).map((c) => c.name);
    this.plots.source.handlers = {
      stored: (s) => {
        if (this.run?.id !== id) return;
        this.run.decimated = s.decimated;
        if (!this.run.channels.length) this.run.channels = s.channels;
        this.plots.setDomain(0, Math.max(d.t || 0, 1e-3));
        this.applyPlots();
      },
      error: (m) => toast(`Loading the series of run ${id}: ${m}`, 'error'),
    };
    this.plots.source.stored(id, names.length ? names : null, 20000);
  }

  private refineTimer: ReturnType<typeof setTimeout> | null = null;
  private refine(view: [number, number] | null): void {
    const run = this.run;
    if (!run || run.live || !run.decimated) return;
    if (this.refineTimer) clearTimeout(this.refineTimer);
    this.refineTimer = setTimeout(() => (view ? this.plots.source.refine(run.id, view[0], view[1]) : this.plots.source.overview()), 250);
  }

  private fill(d: RunDetail): void {
    const run = this.run;
    if (!run || run.id !== d.id) return;
    run.summary = d;
    run.detail = d;
    if (d.events?.length && run.events.length <= d.events.length) run.events = d.events.slice();
    if (d.metrics) run.metrics = d.metrics;
    if (d.status !== 'running') {
      run.status = d.status;
      run.cause = d.end?.cause ?? run.cause;
      run.live = false;
    }
    run.t = Math.max(run.t, d.t ?? 0);
    run.joints = d.joints ?? run.joints;
    this.renderRun();
    this.renderBar();
  }

  private attachLive(id: number, duration: number, ideal: boolean): void {
    const run: RunState = { ...this.newRun(id, { duration }, true), ideal };
    this.run = run;
    this.plots.reset();
    this.plots.setDomain(0, duration);
    this.plots.streaming = true;
    this.renderRun();
    this.plots.source.handlers = {
      header: (hd) => {
        if (this.run !== run) return;
        run.joints = hd.joints?.length ? hd.joints : run.joints;
        run.channels = hd.channels;
        run.summary = hd.run;
        if (hd.run?.duration) run.duration = hd.run.duration;
        this.plots.setDomain(0, run.duration);
        this.applyPlots();
        this.renderRun();
      },
      event: (e) => {
        if (this.run !== run) return;
        if (run.events.some((x) => x.t === e.t && x.name === e.name && String(x.new) === String(e.new))) return;
        run.events.push(e);
        this.refreshMarkers();
      },
      status: (s) => {
        if (this.run !== run) return;
        run.status = s.status;
        run.t = s.t ?? run.t;
        run.cause = s.cause ?? '';
        if (s.status !== 'running') {
          run.live = false;
          this.plots.streaming = false;
          toast(`Run ${run.id} ${s.status}${s.cause ? ': ' + s.cause : ''}.`, s.status === 'completed' ? 'ok' : s.status === 'stopped' ? 'info' : 'error');
        }
        this.renderRun();
      },
      metrics: (m) => {
        if (this.run !== run) return;
        run.metrics = m;
        this.renderRun();
      },
      progress: (p) => {
        if (this.run !== run) return;
        run.t = p.t;
        if (p.duration) run.duration = p.duration;
      },
      wsError: () => this.run === run && run.status === 'running' && toast(`Lost the live stream of run ${id}.`, 'error'),
      closed: () => {
        if (this.run !== run) return;
        api
          .run(id)
          .then((d) => {
            if (this.run !== run) return;
            if (d.status === 'running') setTimeout(() => this.run === run && this.plots.source.live(wsUrl(id), run.duration), 500);
            else {
              this.plots.streaming = false;
              this.fill(d);
            }
          })
          .catch((e) => toast(errorMessage(e, `Reading run ${id}`), 'error'));
      },
    };
    this.plots.source.live(wsUrl(id), duration);
  }

  // ---------- plots ----------

  private applyPlots(): void {
    const run = this.run;
    if (!run || !run.channels.length) return;
    const scen = run.summary?.scenario ?? this.setup.scenario?.id ?? '';
    const ctrl = run.summary?.controller ?? this.setup.controller?.id ?? '';
    const sc = this.setup.scenarios.find((x) => x.id === scen);
    // the user's stored choice, or (none yet) the run's initial one: a task run adds its path
    const stored = localStorage.getItem(choiceKey(scen, ctrl));
    const plotsOf = (c: PlotChoice) => runPlots(run.channels, sc?.joints ?? run.joints, c, this.setup.controllers.get(ctrl)?.params ?? [], run.detail?.params ?? this.applied, { axes: sc?.axes, walls: sc?.walls });
    let r = plotsOf(parseChoice(stored));
    if (!stored) r = plotsOf(r.initial);
    this.choice = stored ? parseChoice(stored) : r.initial;
    const { defaults, shown, infos, suggestions } = r;
    this.plots.setDefs(shown);
    if (sc && scen !== this.armScenario) {
      this.armScenario = scen;
      void this.arm.setScenario(sc.plant, sc.dof, sc.walls ?? []).then(() => this.plots.setProbe(this.arm.channels));
    }
    this.plots.setCursor(null);
    this.chooser.set(this.choice, { defaults, shown, channels: infos, suggestions });
    this.refreshMarkers();
  }

  private refreshMarkers(): void {
    const run = this.run;
    if (!run) return;
    const ideal = run.detail?.ideal ?? run.summary?.ideal ?? run.ideal;
    const plant = ideal ? [] : plantChanges(this.setup.scenarios.find((s) => s.id === (run.summary?.scenario ?? this.setup.scenario?.id))?.plant);
    const m = markerEvents(run.events as (RunEvent & Record<string, unknown>)[], plant, run.duration);
    this.plots.setEvents(m);
    this.eventList.render(m, run.live ? 'No changes yet — change a gain marked "live" to tune.' : 'No gain changes.');
    const local = metricMarkers(run.metrics);
    this.plots.setLocalMarkers(local);
  }

  // ---------- rendering ----------

  private renderBar(): void {
    const run = this.run;
    this.setup.lock(this.isRunning);
    const blocked = session.refusal('start_run') ?? (!this.setup.controller ? 'Pick a controller first.' : this.params.state.blockReason());
    // Another's run: its gains and Stop are not this user's to use (the reason is shown).
    const stopRefused = runRefusal(run?.detail?.you_may, 'control');
    if (stopRefused && this.isRunning) {
      for (const e of this.params.el.querySelectorAll<HTMLInputElement | HTMLButtonElement>('input, button, select')) e.disabled = true;
      this.params.el.title = stopRefused;
    } else {
      this.params.el.title = '';
    }
    const mayStart = !session.refusal('start_run');
    this.runbar.render({ id: run?.id ?? null, status: run?.status ?? '', summary: run?.summary ?? null, t: Math.max(run?.t ?? 0, this.plots.tLast), duration: run?.duration ?? 0, running: this.isRunning, blocked, stopRefused, canRunAgain: !!run?.detail && !this.isRunning && mayStart, canSimBeside: !!run?.detail && !this.isRunning && run.detail.backend === 'hardware' && mayStart, cause: run?.cause ?? '', readout: this.readoutText() });
    document.title = run ? `Run #${run.id} · ${run.status} — RobustLab` : 'RobustLab';
  }

  private readoutText(): string {
    const run = this.run;
    if (!run) return '';
    const n = this.plots.samples;
    return `${n.toLocaleString('en-US')} samples${run.live ? ` · ${this.plots.fps} fps` : ''}${this.plots.thinned ? ' · thinned' : ''}`;
  }

  private renderRun(): void {
    const run = this.run;
    this.emptyEl.hidden = !!run;
    this.plotsEl.hidden = !run;
    const reset = h('button', { type: 'button', class: 'btn btn-sm', title: 'Plots: drag to zoom, shift+drag or shift+wheel to pan, ctrl+wheel to zoom, double-click or 0 to reset' }, '⤢ reset zoom');
    reset.addEventListener('click', () => this.plots.resetZoom());
    clear(this.toolsEl, run ? [this.chooser.button, reset, h('span', { class: 'spacer' }), exportLinks(run.id)] : null);
    this.refreshMarkers();
    if (run) this.arm.setReplay(!run.live, run.t || run.duration);
    if (!run) clear(this.metricsEl, h('p', { class: 'empty' }, 'Metrics appear when a run ends.'));
    else if (run.metrics) clear(this.metricsEl, metricsTable(run.metrics, run.joints));
    else clear(this.metricsEl, h('p', { class: 'empty' }, run.status === 'running' ? 'Metrics appear when the run ends.' : 'No metrics stored for this run.'));
    this.renderBar();
  }

  private updateReadout(): void {
    const now = performance.now();
    if (now - this.lastReadout < 100) return;
    this.lastReadout = now;
    this.renderBar();
    this.runbar.readout.dataset.samples = String(this.plots.samples);
    this.runbar.readout.dataset.fps = String(this.plots.fps);
  }
}
