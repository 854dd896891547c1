// The shell: header with the navigation built from the view table, the hardware strip, and the
// hash router (app/router.ts).
import 'uplot/dist/uPlot.min.css';
import './style.css';
import { api } from './api';
import { resolve } from './app/router';
import { makeViews } from './app/views';
import { h } from './ui/dom';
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
  const header = h('header', { class: 'topbar' }, h('span', { class: 'brand' }, h('span', { class: 'logo', 'aria-hidden': 'true' }, '∿'), 'RobustLab'), h('nav', { 'aria-label': 'Views' }, tabs), h('span', { class: 'spacer' }), health, themeBtn);
  const app = document.getElementById('app')!;
  const hardware = new HardwareBar();
  hardware.onPresence = (present) => views.live.setHardwarePresent(present);
  app.append(header, hardware.el, h('main', { class: 'views', id: 'main' }, views.table.map((v) => v.el)));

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

  for (const v of views.table) await v.init?.();
  hardware.start();

  const route = () => {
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
