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
