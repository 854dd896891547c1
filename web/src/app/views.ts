// The view table: one row per page of the dashboard (see app/router.ts). New pages — sign-in
// and booking (accounts), exercises, studies — add a module and a row here.
import { AuditView } from '../ui/audit';
import { BookingsView } from '../ui/bookings';
import { CompareView } from '../ui/compare';
import { ExercisesView } from '../ui/exercises';
import { HistoryView } from '../ui/history';
import { LiveView } from '../ui/live/view';
import { SignInView } from '../ui/signin';
import { studiesRow } from '../ui/study';
import { navigate, type ViewModule } from './router';

export interface Views {
  live: LiveView;
  history: HistoryView;
  compare: CompareView;
  signin: SignInView;
  bookings: BookingsView;
  audit: AuditView;
  table: ViewModule[];
}

export function makeViews(): Views {
  const live = new LiveView();
  const history = new HistoryView();
  const compare = new CompareView();
  const signin = new SignInView();
  const bookings = new BookingsView();
  const audit = new AuditView();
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
    { id: 'bookings', label: 'Bookings', el: bookings.el, show: () => bookings.load() },
    { id: 'audit', label: 'Audit', el: audit.el, show: () => audit.load() },
    { id: 'signin', el: signin.el, show: (m) => signin.show(m.query.get('next')) },
    { id: 'exercises', label: 'Exercises', el: exercises.el, show: (m) => exercises.show(m.parts) },
    studiesRow(live),
  ];
  return { live, history, compare, signin, bookings, audit, table };
}
