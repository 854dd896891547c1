// The view table: one row per page of the dashboard (see app/router.ts). New pages — sign-in
// and booking (accounts), exercises, studies — add a module and a row here.
import { CompareView } from '../ui/compare';
import { ExercisesView } from '../ui/exercises';
import { HistoryView } from '../ui/history';
import { LiveView } from '../ui/live/view';
import { navigate, type ViewModule } from './router';

export interface Views {
  live: LiveView;
  history: HistoryView;
  compare: CompareView;
  table: ViewModule[];
}

export function makeViews(): Views {
  const live = new LiveView();
  const history = new HistoryView();
  const compare = new CompareView();
  const exercises = new ExercisesView();
  history.onOpen = (id) => navigate(`#/run/${id}`);
  history.onCompare = (ids) => navigate(`#/compare?ids=${ids.join(',')}`);
  const table: ViewModule[] = [
    {
      id: 'live',
      aliases: ['run'],
      label: 'Live',
      el: live.el,
      show: (m) => {
        if (m.parts[0] === 'run' && Number(m.parts[1]) > 0) void live.open(Number(m.parts[1]));
      },
      init: () => live.init(),
      onTheme: () => live.onTheme(),
    },
    { id: 'history', label: 'History', el: history.el, show: () => history.load(), init: () => history.setOptions(live.scenarioList, live.controllerList) },
    {
      id: 'compare',
      label: 'Compare',
      el: compare.el,
      show: (m) => {
        const ids = (m.query.get('ids') ?? '')
          .split(',')
          .map(Number)
          .filter((n) => n > 0);
        history.selectIds(ids);
        return compare.show(ids);
      },
      onTheme: () => compare.onTheme(),
    },
    { id: 'exercises', label: 'Exercises', el: exercises.el, show: (m) => exercises.show(m.parts) },
  ];
  return { live, history, compare, table };
}
