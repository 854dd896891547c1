// The exercises pages (docs/exercises.md): #/exercises lists the course; #/exercises/ID opens an
// exercise (instructions with equations, then per task: the gains the student may set, a run
// of the task, its submission and the grade per criterion with the measured value, the bound
// and the feedback); #/exercises/class/NAME is the instructor's grade table (students × tasks,
// filters, each cell opening the submitted run, CSV export); the preview runs the reference
// solutions and the typical wrong answers.
import katex from 'katex';
import 'katex/dist/katex.min.css';
import './exercises.css';
import { errorMessage } from '../lib/errors';
import {
  BACKEND_WORDS,
  afterSubmit,
  attemptRequest,
  cellState,
  filterStudents,
  gainProblem,
  measuredText,
  parseGain,
  parseOverride,
  pointsText,
  standingText,
  taskBackends,
  whereText,
  type CellState,
  type ClassGrades,
  type ExerciseDetail,
  type ExerciseParam,
  type ExerciseSummary,
  type ExerciseTask,
  type Grade,
  type RunBackend,
  type Submission,
} from '../lib/exercises';
import { renderInstructions } from '../lib/exercises-markdown';
import { fmtDate } from '../lib/format';
import { call } from '../lib/http';
import { api } from '../api';
import { clear, confirmDialog, h, toast } from './dom';

const enc = encodeURIComponent;

type Me = { mode: string; user: { role: string; class: string | null } | null } | null;
const whoAmI = (): Promise<Me> => call<NonNullable<Me>>('GET', '/api/me').catch(() => null);
/** Instructors, admins and the local user of a single-user labd see the preview and grades. */
const teaches = (me: Me) => !me || me.mode === 'single-user' || me.user?.role === 'admin' || me.user?.role === 'instructor';

function mathHtml(tex: string, display: boolean): string {
  try {
    return katex.renderToString(tex, { displayMode: display, throwOnError: false, output: 'htmlAndMathml' });
  } catch {
    return tex;
  }
}

function markdown(md: string, cls = 'ex-md'): HTMLElement {
  const el = h('div', { class: cls });
  el.innerHTML = renderInstructions(md, mathHtml);  // escaped source, KaTeX's own markup
  return el;
}

/** Polls GET /api/runs/{id} until the run has ended; its end status and cause (diverged, failed: why). */
async function waitEnded(id: number, onTick: (t: number, duration: number) => void): Promise<{ status: string; cause: string }> {
  for (;;) {
    const r = await api.run(id);
    if (r.status !== 'running') return { status: r.end?.status ?? r.status, cause: r.end?.cause ?? '' };
    onTick(r.t, r.duration);
    await new Promise((res) => setTimeout(res, 250));
  }
}

export function gradeView(g: Grade, s?: Submission): HTMLElement {
  const rows = g.criteria.map((c) =>
    h(
      'tr',
      { class: c.passed ? 'pass' : 'fail', 'data-criterion': c.name },
      h('td', { class: 'mark' }, c.passed ? '✓' : '✗'),
      h('td', null, c.name),
      h('td', { class: 'num' }, measuredText(c.measured)),
      h('td', null, c.bound),
      h('td', { class: 'num' }, pointsText(c.earned, c.points)),
      h('td', { class: 'feedback' }, c.feedback),
    ),
  );
  const qrows = g.questions.map((q) =>
    h(
      'tr',
      { class: q.passed === null ? 'pending' : q.passed ? 'pass' : 'fail', 'data-question': q.id },
      h('td', { class: 'mark' }, q.passed === null ? '…' : q.passed ? '✓' : '✗'),
      h('td', null, `question ${q.id}`),
      h('td', null, q.answer === null || q.answer === undefined ? '—' : String(q.answer)),
      h('td', null, q.expected && typeof q.expected === 'object' && 'value' in (q.expected as object) ? `${measuredText((q.expected as { value: number }).value)} ± ${measuredText((q.expected as { tolerance: number }).tolerance)}` : ''),
      h('td', { class: 'num' }, pointsText(q.earned, q.points)),
      h('td', { class: 'feedback' }, q.feedback),
    ),
  );
  const head = h(
    'div',
    { class: 'grade-head' },
    h('strong', { class: g.passed ? 'ok' : 'bad', 'data-grade': g.passed ? 'passed' : 'failed' }, g.passed ? (g.pending ? 'Passed (a written answer awaits your instructor)' : 'Passed') : 'Not passed'),
    ' ',
    h('span', { class: 'points' }, pointsText(s ? s.final_points : g.points, g.max_points), ' points'),
    s?.override ? h('span', { class: 'muted' }, ` (set by ${s.override.by}: ${s.override.comment})`) : null,
    s?.late ? h('span', { class: 'badge late' }, 'late') : null,
    s?.run ? h('a', { href: `#/run/${s.run}`, class: 'btn btn-sm' }, `run ${s.run}`) : null,
  );
  return h(
    'div',
    { class: 'grade card', 'data-submission': s?.id ?? '' },
    head,
    g.notes.length ? h('div', { class: 'muted' }, g.notes.join('; ')) : null,
    h('table', { class: 'grade-table' }, h('thead', null, h('tr', null, h('th'), h('th', null, 'criterion'), h('th', null, 'measured'), h('th', null, 'bound'), h('th', null, 'points'), h('th', null, 'feedback'))), h('tbody', null, rows, qrows)),
  );
}

class TaskCard {
  readonly el: HTMLElement;
  private controllerSel = h('select', { class: 'ex-controller' });
  private paramsBox = h('div', { class: 'ex-params' });
  private answers = new Map<string, () => unknown>();
  private status = h('div', { class: 'ex-status muted', role: 'status' });
  private gradeBox = h('div', { class: 'ex-grade' });
  private runBtn = h('button', { type: 'button', class: 'btn btn-primary', 'data-action': 'run' }, 'Run');
  private submitBtn = h('button', { type: 'button', class: 'btn', 'data-action': 'submit', disabled: true }, 'Submit');
  private backendSel: HTMLSelectElement | null = null;
  private leftEl = h('div', { class: 'muted ex-left' });
  private inputs = new Map<string, HTMLInputElement>();
  /** the ended run of the gains on the form, to submit; null once the gains change */
  private runId: number | null = null;
  /** bumped by every change of the gains or the controller: a run of older gains is not submitted */
  private formGen = 0;
  private you: ExerciseTask['you'];

  constructor(private ex: ExerciseDetail, private task: ExerciseTask) {
    for (const c of task.controllers) this.controllerSel.append(h('option', { value: c }, ex.controllers_detail[c]?.name ?? c));
    this.controllerSel.addEventListener('change', () => {
      this.renderParams();
      this.formChanged();
    });
    this.paramsBox.addEventListener('input', () => this.formChanged());
    const backends = taskBackends(task);
    if (backends.length > 1) {
      this.backendSel = h('select', { class: 'ex-backend', 'aria-label': 'Where the run goes' }, backends.map((b) => h('option', { value: b }, BACKEND_WORDS[b])));
      this.backendSel.addEventListener('change', () => this.formChanged());
    }
    this.runBtn.addEventListener('click', () => void this.run());
    this.submitBtn.addEventListener('click', () => void this.submit());
    if (!task.needs_run) this.runBtn.hidden = true;
    this.you = task.you;
    const you = task.you;
    const questions = task.questions.map((q) => this.questionField(q));
    this.el = h(
      'section',
      { class: 'ex-task card', 'data-task': task.id },
      h('h3', null, task.title, ' ', h('span', { class: 'muted' }, `${task.max_points} points`)),
      markdown(task.instructions),
      h('div', { class: 'muted ex-where' }, `${whereText(task)}, ${task.duration} s`, task.plant ? `; plant: ${task.plant}` : ''),
      h('ul', { class: 'ex-criteria' }, task.criteria.map((c) => h('li', null, `${c.name} — ${c.points} pt`))),
      task.needs_run ? h('div', { class: 'ex-form' }, h('label', null, 'controller ', this.controllerSel), this.paramsBox) : null,
      questions.length ? h('div', { class: 'ex-questions' }, questions) : null,
      h('div', { class: 'ex-actions' }, this.backendSel, this.runBtn, this.submitBtn, this.status),
      this.leftEl,
      this.gradeBox,
    );
    this.renderParams();
    this.showStanding();
    if (you?.latest) this.gradeBox.replaceChildren(h('div', { class: 'muted' }, `Your latest submission (${fmtDate(you.latest.submitted_at)}):`), gradeView(you.latest.grade, you.latest));
  }

  private questionField(q: ExerciseTask['questions'][number]): HTMLElement {
    let field: HTMLElement;
    if (q.kind === 'choice') {
      const name = `q-${this.task.id}-${q.id}`;
      const opts = (q.choices ?? []).map((c, i) => h('label', { class: 'choice' }, h('input', { type: 'radio', name, value: String(i) }), ' ', c));
      field = h('div', null, opts);
      this.answers.set(q.id, () => {
        const sel = field.querySelector<HTMLInputElement>('input:checked');
        return sel ? Number(sel.value) : null;
      });
    } else if (q.kind === 'number') {
      const inp = h('input', { type: 'number', step: 'any', 'data-question': q.id });
      field = h('span', null, inp, q.unit ? ` ${q.unit}` : '');
      this.answers.set(q.id, () => (inp.value === '' ? null : Number(inp.value)));
    } else {
      const ta = h('textarea', { rows: 3, cols: 60, 'data-question': q.id });
      field = ta;
      this.answers.set(q.id, () => ta.value || null);
    }
    return h('div', { class: 'ex-question' }, markdown(q.text, 'ex-md inline'), field);
  }

  private renderParams(): void {
    const c = this.ex.controllers_detail[this.controllerSel.value];
    this.inputs.clear();
    if (!c) return;
    const editable = c.params.filter((p) => p.editable);
    const locked = c.params.filter((p) => !p.editable);
    clear(
      this.paramsBox,
      h('div', { class: 'ex-editable' }, editable.map((p) => this.paramField(p))),
      locked.length ? h('div', { class: 'muted ex-locked' }, 'fixed: ', locked.map((p) => `${p.name} = ${(p.value ?? []).join(', ')}`).join('; ')) : null,
    );
  }

  private paramField(p: ExerciseParam): HTMLElement {
    const inp = h('input', { type: 'text', size: 10, value: (p.value ?? []).join(', '), 'data-param': p.name });
    this.inputs.set(p.name, inp);
    return h('label', { class: 'ex-param', title: p.description ?? '' }, `${p.symbol ?? p.name} `, inp, p.range ? h('span', { class: 'muted' }, ` [${p.range[0]}, ${p.range[1]}]`) : null);
  }

  private get noneLeft(): boolean {
    return this.you?.submissions_left === 0;
  }

  /** The "N submissions left" line, and Submit only with something to submit and a submission left. */
  private showStanding(): void {
    this.leftEl.textContent = standingText(this.you);
    const ready = !this.task.needs_run || this.runId !== null;
    this.submitBtn.disabled = !ready || this.noneLeft;
    this.submitBtn.title = this.noneLeft ? 'You have used every submission of this task' : ready ? '' : 'Run the task with these gains first';
  }

  /** The gains or the controller changed: the run shown is no longer theirs. */
  private formChanged(): void {
    this.formGen++;
    if (this.runId === null) return;
    this.runId = null;
    delete this.status.dataset.run;
    this.status.append(h('span', { class: 'ex-stale' }, ' — the gains changed since: run again to submit'));
    this.showStanding();
  }

  private backend(): RunBackend {
    return (this.backendSel?.value as RunBackend | undefined) ?? taskBackends(this.task)[0];
  }

  private params(): Record<string, number[]> | string {
    const c = this.ex.controllers_detail[this.controllerSel.value];
    const out: Record<string, number[]> = {};
    for (const p of c.params.filter((x) => x.editable)) {
      const vals = parseGain(this.inputs.get(p.name)?.value ?? '');
      const problem = gainProblem(p, vals);
      if (problem) return problem;
      out[p.name] = vals as number[];
    }
    return out;
  }

  private async run(): Promise<void> {
    const params = this.params();
    if (typeof params === 'string') {
      this.status.textContent = params;
      return;
    }
    const gen = this.formGen;
    const backend = this.backend();
    const where = BACKEND_WORDS[backend].toLowerCase();
    this.runBtn.disabled = true;
    this.runId = null;
    this.showStanding();
    delete this.status.dataset.run;
    try {
      const r = await call<{ id: number }>('POST', `/api/exercises/${enc(this.ex.id)}/tasks/${enc(this.task.id)}/runs`, attemptRequest(backend, this.controllerSel.value, params));
      this.status.textContent = `run ${r.id} ${where}: starting…`;
      const end = await waitEnded(r.id, (t, duration) => (this.status.textContent = `run ${r.id} ${where}: t = ${t.toFixed(2)} of ${duration} s`));
      clear(this.status, `run ${r.id} ${where}: ${end.status}${end.cause ? ` (${end.cause})` : ''} `, h('a', { href: `#/run/${r.id}` }, 'open'));
      this.status.dataset.run = String(r.id);
      this.status.dataset.end = end.status;
      if (gen === this.formGen) this.runId = r.id;
      else this.status.append(h('span', { class: 'ex-stale' }, ' — the gains changed while it ran: run again to submit'));
      this.showStanding();
    } catch (err) {
      this.status.textContent = errorMessage(err, 'Run');
    } finally {
      this.runBtn.disabled = false;
    }
  }

  private async submit(): Promise<void> {
    const answers: Record<string, unknown> = {};
    for (const [id, get] of this.answers) {
      const v = get();
      if (v !== null) answers[id] = v;
    }
    const body: Record<string, unknown> = { answers };
    if (this.task.needs_run) {
      if (this.runId === null) return this.showStanding();
      body.run = this.runId;
    }
    this.submitBtn.disabled = true;
    try {
      const s = await call<Submission>('POST', `/api/exercises/${enc(this.ex.id)}/tasks/${enc(this.task.id)}/submissions`, body);
      this.gradeBox.replaceChildren(gradeView(s.grade, s));
      if (this.you) this.you = afterSubmit(this.you, s);
      toast(s.passed ? 'Submitted: passed' : 'Submitted: not passed', s.passed ? 'ok' : 'info');
    } catch (err) {
      this.status.textContent = errorMessage(err, 'Submit');
    } finally {
      this.showStanding();
    }
  }
}

export class ExercisesView {
  readonly el = h('div', { class: 'view exercises', id: 'view-exercises', hidden: true });
  private seq = 0;

  async show(parts: string[]): Promise<void> {
    const seq = ++this.seq;
    try {
      if (parts[0] === 'class') await this.showClass(seq, parts[1] ?? '-');
      else if (parts[0]) await this.showExercise(seq, parts[0]);
      else await this.showList(seq);
    } catch (err) {
      if (seq === this.seq) clear(this.el, h('div', { class: 'card error' }, errorMessage(err, 'Exercises')));
    }
  }

  private async showList(seq: number): Promise<void> {
    const [{ exercises }, me] = await Promise.all([
      call<{ exercises: ExerciseSummary[] }>('GET', '/api/exercises'),
      whoAmI(),
    ]);
    if (seq !== this.seq) return;
    const courses = [...new Set(exercises.map((e) => e.course))];
    // The grade table: the local user's (every submission), an admin's, or an instructor's class.
    const role = me?.user?.role;
    const gradeClass = !me || me.mode === 'single-user' || role === 'admin' ? '-' : role === 'instructor' && me.user?.class ? me.user.class : null;
    clear(
      this.el,
      h('div', { class: 'toolbar card' }, h('strong', null, 'Exercises'), h('span', { class: 'spacer' }),
        gradeClass ? h('a', { href: `#/exercises/class/${enc(gradeClass)}`, class: 'btn btn-sm', id: 'ex-class-link' }, gradeClass === '-' ? 'grade table' : `grade table of ${gradeClass}`) : null),
      courses.map((c) =>
        h(
          'section',
          { class: 'card ex-course' },
          h('h2', null, c || 'Exercises'),
          h('ol', { class: 'ex-list' }, exercises.filter((e) => e.course === c).map((e) =>
            h('li', { 'data-exercise': e.id }, h('a', { href: `#/exercises/${e.id}` }, e.title), h('div', { class: 'muted' }, e.summary), h('div', { class: 'muted' }, `${e.tasks.length} tasks, ${e.max_points} points`, e.deadline ? `, due ${fmtDate(e.deadline)}` : '')),
          )),
        ),
      ),
    );
  }

  private async showExercise(seq: number, id: string): Promise<void> {
    const [ex, me] = await Promise.all([call<ExerciseDetail>('GET', `/api/exercises/${enc(id)}`), whoAmI()]);
    if (seq !== this.seq) return;
    const preview = h('div', { class: 'ex-preview' });
    const previewBtn = h('button', { type: 'button', class: 'btn btn-sm', 'data-action': 'preview' }, 'preview the reference solutions');
    previewBtn.addEventListener('click', async () => {
      previewBtn.disabled = true;
      preview.textContent = 'running the reference solutions and the typical wrong answers…';
      try {
        const p = await call<{ ok: boolean; tasks: { task: string; ok: boolean; problems: string[]; reference?: { grade: Grade }; wrong?: { grade: Grade; solution: { why: string } } }[] }>('GET', `/api/exercises/${enc(id)}/preview`);
        clear(preview, h('div', { class: p.ok ? 'ok' : 'bad' }, p.ok ? 'Every reference solution passes and every wrong answer fails.' : 'The exercise has problems:'),
          p.tasks.map((t) => h('details', { class: 'card' }, h('summary', null, `task ${t.task}: ${t.ok ? 'ok' : t.problems.join('; ')}`),
            t.reference ? [h('div', null, 'reference solution'), gradeView(t.reference.grade)] : null,
            t.wrong ? [h('div', null, `typical wrong answer: ${t.wrong.solution.why}`), gradeView(t.wrong.grade)] : null)));
      } catch (err) {
        preview.textContent = errorMessage(err, 'Preview');
      } finally {
        previewBtn.disabled = false;
      }
    });
    clear(
      this.el,
      h('div', { class: 'toolbar card' }, h('a', { href: '#/exercises', class: 'btn btn-sm' }, '‹ exercises'), h('span', { class: 'spacer' }), teaches(me) ? previewBtn : null),
      h(
        'article',
        { class: 'card ex-exercise', 'data-exercise': ex.id },
        h('h2', null, ex.title),
        h('div', { class: 'muted' }, ex.course, ex.deadline ? ` — due ${fmtDate(ex.deadline)}` : '', ex.late ? ' (the deadline has passed: submissions are marked late)' : ''),
        ex.goals.length ? h('ul', { class: 'ex-goals' }, ex.goals.map((g) => h('li', null, g))) : null,
        markdown(ex.instructions),
      ),
      preview,
      ex.tasks.map((t) => new TaskCard(ex, t).el),
    );
  }

  private async showClass(seq: number, cls: string): Promise<void> {
    const g = await call<ClassGrades>('GET', `/api/classes/${enc(cls)}/grades`);
    if (seq !== this.seq) return;
    const columns = g.exercises.flatMap((e) => e.tasks.map((t) => ({ key: `${e.id}/${t.id}`, label: `${e.id} ${t.id}`, max: t.max_points })));
    const nameIn = h('input', { type: 'search', placeholder: 'student', size: 12, id: 'ex-f-name' });
    const colSel = h('select', { id: 'ex-f-task' }, h('option', { value: '' }, 'any task'), columns.map((c) => h('option', { value: c.key }, c.label)));
    const stateSel = h('select', { id: 'ex-f-state' }, ['any', 'passed', 'failed', 'pending', 'none'].map((s) => h('option', { value: s }, s === 'none' ? 'not submitted' : s)));
    const tableBox = h('div', { class: 'history-table ex-class-table' });
    const render = () => {
      const students = filterStudents(g, nameIn.value, colSel.value, stateSel.value as CellState | 'any');
      const head = h('tr', null, h('th', null, 'student'), columns.map((c) => h('th', { title: c.key }, c.label, h('div', { class: 'muted' }, `${c.max}`))), h('th', null, 'total'));
      const rows = students.map((s) =>
        h('tr', { 'data-student': s.name }, h('td', null, s.display_name, h('div', { class: 'muted' }, s.name)),
          columns.map((c) => {
            const cell = s.cells[c.key];
            const st = cellState(cell);
            return h('td', { class: `cell ${st}`, 'data-cell': c.key },
              cell ? h(cell.run ? 'a' : 'span', { href: cell.run ? `#/run/${cell.run}` : null, class: 'ex-points', title: cell.late ? 'late' : '' }, measuredText(cell.points), cell.overridden ? '*' : '', cell.late ? ' (late)' : '') : '—',
              cell ? h('button', { type: 'button', class: 'btn btn-xs', title: 'override the points', onclick: () => void this.override(cell.submission, cell.max_points, cls) }, '✎') : null);
          }),
          h('td', { class: 'num' }, measuredText(s.total))));
      clear(tableBox, students.length ? h('table', null, h('thead', null, head), h('tbody', null, rows)) : h('div', { class: 'empty-state' }, 'No submissions match.'));
    };
    for (const el of [nameIn, colSel, stateSel]) el.addEventListener('input', render);
    clear(
      this.el,
      h('div', { class: 'toolbar card' }, h('a', { href: '#/exercises', class: 'btn btn-sm' }, '‹ exercises'), h('strong', null, cls === '-' ? 'All submissions' : `Class ${cls}`),
        h('label', null, 'student ', nameIn), h('label', null, 'task ', colSel), h('label', null, 'state ', stateSel), h('span', { class: 'spacer' }),
        h('a', { href: `/api/classes/${enc(cls)}/grades.csv`, class: 'btn btn-sm', download: '', id: 'ex-csv' }, 'export CSV')),
      tableBox,
    );
    render();
  }

  private async override(submission: number, max: number, cls: string): Promise<void> {
    const typed = prompt(`Points from 0 to ${max} (leave empty to remove the override and give back the graded points)`);
    if (typed === null) return;
    const parsed = parseOverride(typed, max);
    if ('error' in parsed) {
      toast(`Override: ${parsed.error}.`, 'error');
      return;
    }
    let comment = '';
    if (parsed.points === null) {
      if (!(await confirmDialog('Remove the override?', 'The submission gets the points of its grade again.', 'Remove the override'))) return;
    } else {
      const why = prompt('Why (shown to the student)');
      if (why === null) return;
      comment = why.trim();
      if (!comment) {
        toast('Override: say why (the student sees it); nothing was changed.', 'error');
        return;
      }
    }
    try {
      await call('PATCH', `/api/submissions/${submission}`, { points: parsed.points, comment });
      await this.show(['class', cls]);
    } catch (err) {
      toast(errorMessage(err, 'Override'), 'error');
    }
  }
}
