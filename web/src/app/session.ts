// The signed-in user for the whole page: loaded from GET /api/me at start-up and after a
// sign-in or sign-out; views read it to hide or disable what the user may not do.
import { api } from '../api';
import { can, refusal, type Me } from '../lib/session';

type Listener = (me: Me | null) => void;

class SessionStore {
  me: Me | null = null;
  private listeners: Listener[] = [];

  async load(): Promise<Me | null> {
    try {
      this.me = await api.me();
    } catch {
      this.me = null; // an older labd without accounts: behave as single-user
    }
    for (const l of this.listeners) l(this.me);
    return this.me;
  }
  onChange(l: Listener): void {
    this.listeners.push(l);
  }
  can(action: string): boolean {
    return can(this.me, action);
  }
  refusal(action: string): string | null {
    return refusal(this.me, action);
  }
  get userName(): string | null {
    return this.me?.user?.name ?? null;
  }
}

export const session = new SessionStore();
