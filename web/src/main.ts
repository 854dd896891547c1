// The shell: header with the navigation built from the view table, the hardware strip, and the
// hash router (app/router.ts).
import 'uplot/dist/uPlot.min.css';
import './style.css';
import { api, authEvents } from './api';
import { resolve } from './app/router';
import { session } from './app/session';
import { makeViews } from './app/views';
import { needsSignIn, whoText } from './lib/session';
import { h } from './ui/dom';
import { CameraPanel } from './ui/camera';
import { HardwareBar } from './ui/hardware';

function initTheme(): () => void {
  const saved = localStorage.getItem('rl-theme');
  const prefersLight = window.matchMedia?.('(prefers-color-scheme: light)').matches;
  document.documentElement.dataset.theme = saved ?? (prefersLight ? 'light' : 'dark');
  return () => {
    const next = document.documentElement.dataset.theme === 'dark' ? 'light' : 'dark';
    document.documentElement.dataset.theme = next;
    localStorage.setItem('rl-theme', next);
  };
}

async function main(): Promise<void> {
  const toggleTheme = initTheme();
  const views = makeViews();
  const tabs = views.table.filter((v) => v.label).map((v) => h('a', { href: `#/${v.id}`, class: 'tab', 'data-tab': v.id }, v.label!));
  const health = h('span', { class: 'health', id: 'health', role: 'status' }, 'connecting…');
  const themeBtn = h('button', { type: 'button', class: 'btn btn-sm', 'aria-label': 'Toggle dark/light theme' }, '◐ theme');
  themeBtn.addEventListener('click', () => {
    toggleTheme();
    for (const v of views.table) v.onTheme?.();
  });
  // Who is signed in (accounts), or the single-user notice.
  const who = h('span', { class: 'who', id: 'who', 'data-testid': 'who' });
  const signOut = h('button', { type: 'button', class: 'btn btn-sm', id: 'signout', hidden: true }, 'Sign out');
  const notice = h('div', { class: 'mode-notice', id: 'mode-notice', role: 'note', hidden: true });
  signOut.addEventListener('click', async () => {
    await api.logout().catch(() => {});
    await session.load();
    location.hash = '#/signin';
  });
  const renderWho = () => {
    const me = session.me;
    who.textContent = whoText(me);
    who.dataset.user = me?.user?.name ?? '';
    who.dataset.role = me?.user?.role ?? (me?.mode === 'single-user' ? 'local' : '');
    signOut.hidden = !me?.user;
    notice.hidden = me?.mode !== 'single-user';
    notice.textContent = me?.notice ?? '';
    for (const t of tabs) {
      if (t.dataset.tab === 'bookings') t.hidden = me?.mode !== 'accounts' || !me?.user;
      if (t.dataset.tab === 'audit') t.hidden = me?.mode !== 'accounts' || !session.can('read_audit');
    }
  };
  session.onChange(renderWho);
  const header = h('header', { class: 'topbar' }, h('span', { class: 'brand' }, h('span', { class: 'logo', 'aria-hidden': 'true' }, '∿'), 'RobustLab'), h('nav', { 'aria-label': 'Views' }, tabs), h('span', { class: 'spacer' }), who, signOut, health, themeBtn);
  const app = document.getElementById('app')!;
  const hardware = new HardwareBar();
  hardware.onPresence = (present) => views.live.setHardwarePresent(present);
  hardware.onSession = (s) => views.live.setHardwareSession(s);
  app.append(header, notice, hardware.el, h('main', { class: 'views', id: 'main' }, views.table.map((v) => v.el)));
  await session.load();
  authEvents.onUnauthorized = () => {
    if (!location.hash.startsWith('#/signin')) {
      void session.load().then(() => {
        if (needsSignIn(session.me)) location.hash = `#/signin?next=${encodeURIComponent(location.hash || '#/live')}`;
      });
    }
  };
  views.signin.onSignedIn = async () => {
    for (const v of views.table) await v.init?.();
  };

  const pollHealth = async () => {
    try {
      const r = await api.health();
      health.textContent = `labd ${r.version} · ${r.runs_active} active`;
      health.className = 'health ok';
    } catch {
      health.textContent = 'labd unreachable';
      health.className = 'health bad';
    }
  };
  void pollHealth();
  setInterval(pollHealth, 5000);

  if (!needsSignIn(session.me)) for (const v of views.table) await v.init?.();
  // The camera beside the plots (labd --camera), for those who may watch it.
  const camera = new CameraPanel(() => !views.live.el.hidden);
  const runSection = views.live.el.querySelector('.run');
  runSection?.insertBefore(camera.el, runSection.querySelector('.bottom'));
  if (session.can('watch_camera')) void camera.start();
  hardware.start();

  const route = () => {
    if (needsSignIn(session.me) && !location.hash.startsWith('#/signin')) {
      location.hash = `#/signin?next=${encodeURIComponent(location.hash || '#/live')}`;
      return;
    }
    const { view, match } = resolve(views.table, location.hash);
    for (const v of views.table) v.el.hidden = v !== view;
    for (const t of tabs) {
      if (t.dataset.tab === view.id) t.setAttribute('aria-current', 'page');
      else t.removeAttribute('aria-current');
    }
    void view.show(match);
  };
  window.addEventListener('hashchange', route);
  route();
}

void main();
