import { describe, expect, it } from 'vitest';
import { afterSubmit, attemptRequest, cellState, filterStudents, gainProblem, measuredText, parseGain, parseOverride, standingText, taskBackends, whereText, type ClassGrades, type Submission } from './exercises';
import { renderInstructions } from './exercises-markdown';

describe('exercise instructions', () => {
  it('renders headings, lists, emphasis and equations, never the source HTML', () => {
    const html = renderInstructions('# Title\n\nThe law $u = -k\\,\\mathrm{sign}(s)$ is **discontinuous**.\n\n$$z_1 = q - q_d$$\n\n- one\n- two <script>x</script>');
    expect(html).toContain('<h3>Title</h3>');
    expect(html).toContain('<span class="math">u = -k\\,\\mathrm{sign}(s)</span>');
    expect(html).toContain('<strong>discontinuous</strong>');
    expect(html).toContain('<div class="math display">z_1 = q - q_d</div>');
    expect(html).toContain('<ul><li>one</li><li>two &lt;script&gt;x&lt;/script&gt;</li></ul>');
    expect(html).not.toContain('<script>');
  });
  it('keeps TeX underscores and stars away from emphasis', () => {
    const html = renderInstructions('With $a_1 * b_2$ and $c_1$ *here*.');
    expect(html).toContain('<span class="math">a_1 * b_2</span>');
    expect(html).toContain('<em>here</em>');
  });
  it('hands equations to the renderer with their display flag', () => {
    const seen: [string, boolean][] = [];
    renderInstructions('$x$ and $$y$$', (t, d) => (seen.push([t, d]), ''));
    expect(seen).toEqual([['y', true], ['x', false]]);
  });
});

describe('exercise forms and grades', () => {
  const c1 = { name: 'c1', value: [20, 20], editable: true, range: [0.5, 100] as [number, number] };
  it('reads gains and names what is outside the range', () => {
    expect(parseGain('6')).toEqual([6]);
    expect(parseGain('6, 8')).toEqual([6, 8]);
    expect(parseGain('6, x')).toBeNull();
    expect(gainProblem(c1, [6, 8])).toBe('');
    expect(gainProblem(c1, [6, 500])).toBe('c1 = 500 is outside [0.5, 100]');
    expect(gainProblem(c1, null)).toContain('enter a number');
  });
  it('shows measured values readably', () => {
    expect(measuredText(null)).toBe('—');
    expect(measuredText(0.24712)).toBe('0.2471');
    expect(measuredText(12340)).toBe('1.234e+4');
    expect(measuredText('completed')).toBe('completed');
  });
  it('filters the class table by name and by a task column state', () => {
    const g = {
      class: 'c',
      exercises: [],
      students: [
        { user_id: 1, name: 'alice', display_name: 'Alice A', class: 'c', total: 7, cells: { 'e/t': { submission: 1, run: 3, points: 7, max_points: 7, passed: true, pending: false, late: false, overridden: false } } },
        { user_id: 2, name: 'bob', display_name: 'Bob B', class: 'c', total: 0, cells: {} },
      ],
    } as ClassGrades;
    expect(filterStudents(g, 'ali', '', 'any').map((s) => s.name)).toEqual(['alice']);
    expect(filterStudents(g, '', 'e/t', 'none').map((s) => s.name)).toEqual(['bob']);
    expect(filterStudents(g, '', 'e/t', 'passed').map((s) => s.name)).toEqual(['alice']);
    expect(cellState(undefined)).toBe('none');
  });
});

describe('where a task runs and what the Run button sends', () => {
  it('a hardware task runs on the arm in real time', () => {
    const t = { backend: 'hardware', simulation_allowed: false };
    expect(taskBackends(t)).toEqual(['hardware']);
    expect(whereText(t)).toBe('On the arm');
    expect(attemptRequest('hardware', 'ibsmc', { c1: [6] })).toEqual({ controller: 'ibsmc', params: { c1: [6] }, backend: 'hardware', mode: 'realtime' });
  });
  it('a hardware task that allows simulation offers both, the arm first', () => {
    const t = { backend: 'hardware', simulation_allowed: true };
    expect(taskBackends(t)).toEqual(['hardware', 'sim']);
    expect(whereText(t)).toBe('On the arm or in simulation (choose below)');
    expect(attemptRequest('sim', 'ibsmc', {})).toEqual({ controller: 'ibsmc', params: {}, backend: 'sim', mode: 'fast' });
  });
  it('a simulation task runs fast in simulation', () => {
    const t = { backend: 'simulation', simulation_allowed: false };
    expect(taskBackends(t)).toEqual(['sim']);
    expect(whereText(t)).toBe('In simulation');
  });
});

describe('submissions left', () => {
  const s = { id: 3 } as Submission;
  it('counts down after each submission and stops at 0', () => {
    let you = { submissions_used: 1, submissions_left: 2 as number | null, latest: null as Submission | null };
    expect(standingText(you)).toBe('2 submissions left');
    you = afterSubmit(you, s);
    expect(you).toEqual({ submissions_used: 2, submissions_left: 1, latest: s });
    expect(standingText(you)).toBe('1 submission left');
    you = afterSubmit(afterSubmit(you, s), s);
    expect(you.submissions_left).toBe(0);
  });
  it('without a limit counts what was submitted', () => {
    expect(standingText(afterSubmit({ submissions_used: 0, submissions_left: null, latest: null }, s))).toBe('1 submitted');
    expect(standingText(undefined)).toBe('');
  });
});

describe('override points', () => {
  it('accepts a number in [0, max] and nothing (= remove the override)', () => {
    expect(parseOverride(' 4.5 ', 7)).toEqual({ points: 4.5 });
    expect(parseOverride('0', 7)).toEqual({ points: 0 });
    expect(parseOverride('7', 7)).toEqual({ points: 7 });
    expect(parseOverride('  ', 7)).toEqual({ points: null });
  });
  it('refuses what is not a finite number, or out of range, naming what is allowed', () => {
    for (const bad of ['abc', '4 points', 'NaN', 'Infinity', '0x10', '1e999', '--1'])
      expect(parseOverride(bad, 7)).toEqual({ error: expect.stringContaining('from 0 to 7') });
    expect(parseOverride('8', 7)).toEqual({ error: '8 points is outside [0, 7]' });
    expect(parseOverride('-1', 7)).toEqual({ error: '-1 points is outside [0, 7]' });
  });
});
