// The exercises' data as labd serves it (GET /api/exercises…, docs/exercises.md) and the
// pure helpers of the exercises pages: the student's parameter form, grade rows, the class
// table's filters.

export interface ExerciseSummary {
  id: string;
  title: string;
  course: string;
  order: number;
  summary: string;
  goals: string[];
  scenario: string;
  controllers: string[];
  deadline: string | null;
  submissions: number;
  max_points: number;
  tasks: { id: string; title: string; backend: string; max_points: number }[];
}

export interface ExerciseParam {
  name: string;
  symbol?: string;
  unit?: string;
  per_joint?: boolean;
  value: number[] | null;
  editable: boolean;
  range?: [number, number];
  description?: string;
}

export interface CriterionResult {
  name: string;
  kind: string;
  measured: number | string | null;
  bound: string;
  passed: boolean;
  points: number;
  earned: number;
  feedback: string;
}

export interface QuestionResult {
  id: string;
  kind: string;
  answer: unknown;
  expected: unknown;
  passed: boolean | null;
  points: number;
  earned: number;
  feedback: string;
}

export interface Grade {
  points: number;
  max_points: number;
  passed: boolean;
  pending: boolean;
  run_status: string | null;
  notes: string[];
  criteria: CriterionResult[];
  questions: QuestionResult[];
}

export interface Submission {
  id: number;
  exercise: string;
  task: string;
  student: string;
  run: number | null;
  submitted_at: string;
  late: boolean;
  grade: Grade;
  points: number;
  max_points: number;
  final_points: number;
  passed: boolean;
  pending: boolean;
  override: { points: number; comment: string; by: string; at: string } | null;
}

export interface ExerciseTask {
  id: string;
  title: string;
  instructions: string;
  backend: string;
  simulation_allowed: boolean;
  plant: string;
  duration: number;
  controllers: string[];
  needs_run: boolean;
  max_points: number;
  criteria: { name: string; kind: string; points: number }[];
  questions: { id: string; text: string; kind: 'number' | 'choice' | 'text'; points: number; unit?: string; choices?: string[] }[];
  you?: { submissions_used: number; submissions_left: number | null; latest: Submission | null };
}

export interface ExerciseDetail extends ExerciseSummary {
  instructions: string;
  late: boolean;
  controllers_detail: Record<string, { id: string; name: string; params: ExerciseParam[] }>;
  tasks: ExerciseTask[] & ExerciseSummary['tasks'];
}

export interface ClassGrades {
  class: string;
  exercises: ExerciseSummary[];
  students: {
    user_id: number;
    name: string;
    display_name: string;
    class: string;
    total: number;
    cells: Record<string, { submission: number; run: number | null; points: number; max_points: number; passed: boolean; pending: boolean; late: boolean; overridden: boolean }>;
  }[];
}

/** Numbers of a gain field: "6" or "6, 8" (one per joint). null when not all are numbers. */
export function parseGain(text: string): number[] | null {
  const parts = text.split(',').map((s) => s.trim()).filter((s) => s !== '');
  if (!parts.length) return null;
  const vals = parts.map(Number);
  return vals.every((v) => Number.isFinite(v)) ? vals : null;
}

/** Why a value is not allowed for an editable parameter, or '' when it is. */
export function gainProblem(p: ExerciseParam, values: number[] | null): string {
  if (!values) return `${p.name}: enter a number (or one per joint, separated by commas)`;
  if (p.range) {
    const [lo, hi] = p.range;
    const bad = values.find((v) => v < lo || v > hi);
    if (bad !== undefined) return `${p.name} = ${bad} is outside [${lo}, ${hi}]`;
  }
  return '';
}

export function measuredText(m: number | string | null): string {
  if (m === null || m === undefined) return '—';
  if (typeof m === 'number') return Math.abs(m) >= 1e4 || (m !== 0 && Math.abs(m) < 1e-3) ? m.toExponential(3) : String(Number(m.toPrecision(4)));
  return String(m);
}

export function pointsText(points: number, max: number): string {
  const f = (x: number) => String(Number(x.toFixed(2)));
  return `${f(points)} / ${f(max)}`;
}

/** The class table's cell state for styling and filtering. */
export type CellState = 'passed' | 'failed' | 'pending' | 'none';
export function cellState(c: { passed: boolean; pending: boolean } | undefined): CellState {
  if (!c) return 'none';
  if (c.pending) return 'pending';
  return c.passed ? 'passed' : 'failed';
}

/** Students of the class table matching a name filter and a state filter on one task column. */
export function filterStudents(
  g: ClassGrades,
  nameFilter: string,
  column: string,
  state: CellState | 'any',
): ClassGrades['students'] {
  const q = nameFilter.trim().toLowerCase();
  return g.students.filter((s) => {
    if (q && !s.name.toLowerCase().includes(q) && !s.display_name.toLowerCase().includes(q)) return false;
    if (state === 'any' || !column) return true;
    return cellState(s.cells[column]) === state;
  });
}

/** Where a run of a task goes: labd's run backends. */
export type RunBackend = 'hardware' | 'sim';
export const BACKEND_WORDS: Record<RunBackend, string> = { hardware: 'On the arm', sim: 'In simulation' };

/** The backends a task's runs may use, the task's own first (the default of the form). */
export function taskBackends(t: Pick<ExerciseTask, 'backend' | 'simulation_allowed'>): RunBackend[] {
  if (t.backend !== 'hardware') return ['sim'];
  return t.simulation_allowed ? ['hardware', 'sim'] : ['hardware'];
}

/** The task's line on where it runs, as the Run button will send it. */
export function whereText(t: Pick<ExerciseTask, 'backend' | 'simulation_allowed'>): string {
  const b = taskBackends(t);
  if (b.length > 1) return `${BACKEND_WORDS.hardware} or ${BACKEND_WORDS.sim.toLowerCase()} (choose below)`;
  return BACKEND_WORDS[b[0]];
}

/** The body of POST /api/exercises/{id}/tasks/{task}/runs: a hardware run goes in real time. */
export function attemptRequest(backend: RunBackend, controller: string, params: Record<string, number[]>) {
  return { controller, params, backend, mode: backend === 'hardware' ? ('realtime' as const) : ('fast' as const) };
}

/** The "submissions left" line of a task ('' without a standing). */
export function standingText(you: ExerciseTask['you']): string {
  if (!you) return '';
  if (you.submissions_left === null) return `${you.submissions_used} submitted`;
  return you.submissions_left === 1 ? '1 submission left' : `${you.submissions_left} submissions left`;
}

/** The standing after one more submission. */
export function afterSubmit(you: NonNullable<ExerciseTask['you']>, s: Submission): NonNullable<ExerciseTask['you']> {
  return {
    submissions_used: you.submissions_used + 1,
    submissions_left: you.submissions_left === null ? null : Math.max(0, you.submissions_left - 1),
    latest: s,
  };
}

/**
 * The instructor's override as typed: '' removes the override (points: null); otherwise a
 * finite number in [0, max]. `error` says what was wrong and what is allowed.
 */
export function parseOverride(text: string, max: number): { points: number | null } | { error: string } {
  const t = text.trim();
  if (t === '') return { points: null };
  const v = /^[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?$/.test(t) ? Number(t) : NaN;
  if (!Number.isFinite(v)) return { error: `"${t}" is not a number; enter points from 0 to ${max}, or nothing to remove the override` };
  if (v < 0 || v > max) return { error: `${t} points is outside [0, ${max}]` };
  return { points: v };
}
