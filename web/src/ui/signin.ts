// The sign-in page (#/signin): user name and password → POST /api/login (the session cookie is
// HttpOnly; the page never sees it), then back to where the user was going.
import { api } from '../api';
import { session } from '../app/session';
import { errorMessage } from '../lib/errors';
import { h } from './dom';

export class SignInView {
  readonly el: HTMLElement;
  private user = h('input', { id: 'signin-user', name: 'username', autocomplete: 'username', required: true, spellcheck: false, autocapitalize: 'none' });
  private password = h('input', { id: 'signin-password', name: 'password', type: 'password', autocomplete: 'current-password', required: true });
  private submit = h('button', { type: 'submit', class: 'btn btn-primary', id: 'signin-submit' }, 'Sign in');
  private message = h('p', { class: 'signin-message', id: 'signin-message', role: 'alert' });
  private note = h('p', { class: 'muted', id: 'signin-note' });
  /** After a successful sign-in (the shell reloads what depends on the user). */
  onSignedIn: () => void | Promise<void> = () => {};
  private next = '#/live';

  constructor() {
    const form = h(
      'form',
      { class: 'signin card', id: 'signin-form', 'aria-labelledby': 'signin-title' },
      h('h1', { id: 'signin-title' }, 'Sign in to RobustLab'),
      h('label', { for: 'signin-user' }, 'User name'),
      this.user,
      h('label', { for: 'signin-password' }, 'Password'),
      this.password,
      this.submit,
      this.message,
      this.note,
    );
    form.addEventListener('submit', (e) => {
      e.preventDefault();
      void this.signIn();
    });
    this.el = h('div', { class: 'view signin-view', id: 'view-signin', hidden: true }, form);
  }

  show(next: string | null): void {
    if (next && next.startsWith('#/') && !next.startsWith('#/signin')) this.next = next;
    this.message.textContent = '';
    this.note.textContent = session.me?.mode === 'single-user' ? 'This labd has no accounts: you are already in (single-user mode).' : 'Your instructor or the lab admin gives you your user name and password.';
    setTimeout(() => this.user.focus(), 0);
  }

  private async signIn(): Promise<void> {
    this.submit.disabled = true;
    this.message.textContent = '';
    try {
      await api.login(this.user.value.trim(), this.password.value);
      this.password.value = '';
      await session.load();
      await this.onSignedIn();
      location.hash = this.next;
    } catch (e) {
      this.message.textContent = errorMessage(e, 'Signing in');
      this.password.select();
    } finally {
      this.submit.disabled = false;
    }
  }
}
