// The study page (#/studies, #/studies/{id}): the studies labd holds and a new one from its
// JSON (the format of docs/studies.md), then one study — its progress, plots and results
// (studydetail.ts).
import './study.css';
import { errorMessage } from '../lib/errors';
import { fmtDate } from '../lib/format';
import { EXAMPLE_STUDY, type StudyRunDetail, type StudySummary } from '../lib/studies';
import { studyApi } from '../lib/studyapi';
import { navigate, type RouteMatch, type ViewModule } from '../app/router';
import { session } from '../app/session';
import { clear, h, toast } from './dom';
import { StudyDetail, studyBadge } from './studydetail';

export class StudyView {
  readonly el: HTMLElement;
  private listEl = h('div', { class: 'study-list', id: 'study-list' });
  private jsonIn = h('textarea', { id: 'study-json', class: 'study-json', rows: 16, spellcheck: false, 'aria-label': 'The study as JSON' });
  private replaceIn = h('input', { type: 'checkbox', id: 'study-replace' });
  private startBtn = h('button', { type: 'button', class: 'btn btn-primary', id: 'study-start' }, 'Run study');
  private errorEl = h('p', { class: 'error', id: 'study-error', role: 'alert', hidden: true });
  private refusedEl = h('p', { class: 'hint muted', id: 'study-refused', hidden: true });
  private home: HTMLElement;
  private detail = new StudyDetail();
  /** "Use these gains": opens the run set-up with the whole gain set of a run of the study */
  onUseGains: (d: StudyRunDetail) => void = () => {};
  onOpen: (id: number) => void = () => {};

  constructor() {
    this.jsonIn.value = JSON.stringify(EXAMPLE_STUDY, null, 2);
    const refresh = h('button', { type: 'button', class: 'btn btn-sm' }, '↻ refresh');
    refresh.addEventListener('click', () => void this.loadList());
    this.home = h(
      'div',
      { class: 'study-home' },
      h(
        'section',
        { class: 'card', 'aria-labelledby': 'study-new-title' },
        h('h2', { class: 'sec-title', id: 'study-new-title' }, 'New study'),
        h(
          'p',
          { class: 'hint muted' },
          'A study runs one controller on one preset over a design of gains and sampled plants (grid, random or Latin hypercube), ranks the runs by its objectives and checks its constraints. ',
          'It runs on the server’s cores; what finishes is kept, so a cancelled study resumes when you run it again.',
        ),
        this.jsonIn,
        h('div', { class: 'actions' }, this.startBtn, h('label', { class: 'hint' }, this.replaceIn, ' discard the stored results of a study with the same id')),
        this.refusedEl,
        this.errorEl,
      ),
      h('section', { class: 'card' }, h('div', { class: 'study-list-head' }, h('h2', { class: 'sec-title' }, 'Studies'), refresh), this.listEl),
    );
    this.el = h('div', { class: 'view studies', id: 'view-studies', hidden: true }, this.home, this.detail.el);
    this.startBtn.addEventListener('click', () => void this.start());
    this.detail.onUseGains = (d) => this.onUseGains(d);
  }

  async show(m: RouteMatch): Promise<void> {
    // Studies use the server's cores: who may run them is the server's permission table.
    const refused = session.refusal('run_study');
    this.startBtn.disabled = !!refused;
    this.startBtn.title = refused ?? 'Run the study on the server';
    this.refusedEl.textContent = refused ?? '';
    this.refusedEl.hidden = !refused;
    const id = Number(m.parts[0]);
    if (id > 0) {
      this.home.hidden = true;
      this.detail.el.hidden = false;
      await this.detail.open(id);
    } else {
      this.detail.close();
      this.detail.el.hidden = true;
      this.home.hidden = false;
      await this.loadList();
    }
  }

  onTheme(): void {
    this.detail.redraw();
  }

  private async start(): Promise<void> {
    this.errorEl.hidden = true;
    let spec: unknown;
    try {
      spec = JSON.parse(this.jsonIn.value);
    } catch (e) {
      this.showError(`The study is not valid JSON: ${(e as Error).message}`);
      return;
    }
    this.startBtn.disabled = true;
    try {
      const s = await studyApi.start(spec, this.replaceIn.checked);
      toast(`Study “${s.name}” started: ${s.total} runs`, 'ok');
      this.onOpen(s.id);
    } catch (e) {
      this.showError(errorMessage(e, 'Starting the study'));
    } finally {
      this.startBtn.disabled = false;
    }
  }

  private showError(msg: string): void {
    this.errorEl.textContent = msg;
    this.errorEl.hidden = false;
  }

  private async loadList(): Promise<void> {
    let list: StudySummary[];
    try {
      list = await studyApi.list();
    } catch (e) {
      clear(this.listEl, h('p', { class: 'error' }, errorMessage(e, 'Loading the studies')));
      return;
    }
    if (!list.length) return void clear(this.listEl, h('p', { class: 'empty' }, 'No study yet. Run one above, or with labctl study run.'));
    clear(
      this.listEl,
      h(
        'table',
        { class: 'table' },
        h('thead', null, h('tr', null, ['study', 'preset · controller', 'status', 'runs', 'started'].map((c) => h('th', { scope: 'col' }, c)))),
        h(
          'tbody',
          null,
          list.map((s) => {
            const open = h('a', { href: `#/studies/${s.id}`, 'data-study': s.id }, s.title || s.name);
            return h(
              'tr',
              { 'data-study-id': s.id },
              h('td', null, open, s.title ? h('div', { class: 'muted hint' }, s.name) : null),
              h('td', null, `${s.scenario} · ${s.controller}`),
              h('td', null, studyBadge(s.status)),
              h('td', { class: 'num' }, `${s.live?.done ?? s.done} / ${s.total}`),
              h('td', null, fmtDate(s.created_at)),
            );
          }),
        ),
      ),
    );
  }
}

/** Where "use these gains" puts them: the live view's run set-up. */
export interface RunSetup {
  useGains(scenario: string, controller: string, params: Record<string, number[]>): void;
}

/** The study page's row of the view table (app/views.ts). */
export function studiesRow(setup: RunSetup): ViewModule {
  const view = new StudyView();
  view.onOpen = (id) => navigate(`#/studies/${id}`);
  view.onUseGains = (d) => {
    setup.useGains(d.scenario, d.controller, d.gains ?? {});
    navigate('#/live');
    toast(`Run ${d.index} of the study: its gains are in the set-up (${d.scenario}, ${d.controller}). Press Start to run it.`, 'ok');
  };
  return { id: 'studies', label: 'Studies', el: view.el, show: (m) => view.show(m), onTheme: () => view.onTheme() };
}
