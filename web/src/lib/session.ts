// Who is signed in, as GET /api/me tells (docs/api.md, "Accounts"), and what the dashboard
// derives from it: the header's name and role, which controls to disable and why, the owner
// of a run, the hardware strip's driver / time left / watchers line. Pure functions: tested
// in session.test.ts.

export type Role = 'admin' | 'instructor' | 'student' | 'observer';

export interface MeUser {
  id: number;
  name: string;
  display_name: string;
  role: Role;
  class: string | null;
}

export interface Permission {
  allowed: boolean;
  reason?: string;
  scope?: string[];
}

export interface Me {
  mode: 'single-user' | 'accounts';
  user: MeUser | null;
  via: 'session' | 'token' | null;
  notice?: string;
  permissions: Record<string, Permission>;
}

/** The asker may do `action` at all (single-user mode: always). */
export function can(me: Me | null, action: string): boolean {
  if (!me || me.mode === 'single-user') return true;
  return me.permissions[action]?.allowed ?? false;
}

/** Why `action` is refused, or null when it is allowed. */
export function refusal(me: Me | null, action: string): string | null {
  if (can(me, action)) return null;
  const r = me?.permissions[action]?.reason;
  return r ? sentence(r) : 'You may not do this.';
}

/** "sign in to start runs" → "Sign in to start runs." */
export function sentence(s: string): string {
  const t = s.trim();
  if (!t) return t;
  const first = t[0].toUpperCase() + t.slice(1);
  return /[.!?]$/.test(first) ? first : `${first}.`;
}

/** The page must ask for a sign-in: accounts mode and nobody signed in. */
export function needsSignIn(me: Me | null): boolean {
  return !!me && me.mode === 'accounts' && !me.user;
}

/** Header text: "Alice A. · student · ctrl101", or the single-user words. */
export function whoText(me: Me | null): string {
  if (!me) return '';
  if (me.mode === 'single-user') return 'single-user mode';
  if (!me.user) return 'not signed in';
  const u = me.user;
  return [u.display_name || u.name, u.role, u.class].filter(Boolean).join(' · ');
}

/** A run's answer "you_may": {control: true | "reason", ...} → the reason, or null when allowed. */
export function runRefusal(youMay: Record<string, true | string> | undefined, key: 'control' | 'delete' | 'share'): string | null {
  if (!youMay || !(key in youMay)) return null;
  const v = youMay[key];
  return v === true ? null : sentence(String(v));
}

/** "4 min 05 s", "58 s", "1 h 02 min". */
export function fmtLeft(seconds: number | null | undefined): string {
  if (seconds === null || seconds === undefined || !Number.isFinite(seconds)) return '';
  const s = Math.max(0, Math.round(seconds));
  if (s < 60) return `${s} s`;
  const m = Math.floor(s / 60);
  if (m < 60) return `${m} min ${String(s % 60).padStart(2, '0')} s`;
  return `${Math.floor(m / 60)} h ${String(m % 60).padStart(2, '0')} min`;
}

export interface SessionPerson {
  name: string | null;
  display_name: string;
  role?: string;
}

export interface SlotBrief {
  id: number;
  start: string;
  end: string;
  left_s: number;
  holder: { name: string; display_name: string } | null;
}

export interface HardwareSession {
  slot: SlotBrief | null;
  next: SlotBrief | null;
  run: number | null;
  driver: SessionPerson | null;
  left_s: number | null;
  watchers: SessionPerson[];
  you: {
    drive: Permission;
    estop: Permission;
    holds_slot: boolean;
    notice?: string;
    limits?: { max_duration: number | null; torque_limit: number | null; speed_limit: number | null; params: Record<string, [number, number]> };
  };
}

/** "alice drives run #12 · 3 min 20 s left" / "free · next: bob at 14:30 UTC". */
export function sessionText(s: HardwareSession | null | undefined): string {
  if (!s) return '';
  const parts: string[] = [];
  if (s.run !== null && s.driver) {
    parts.push(`${s.driver.display_name} drives run #${s.run}`);
    if (s.left_s !== null) parts.push(`${fmtLeft(s.left_s)} left`);
  } else if (s.slot?.holder) {
    parts.push(`slot of ${s.slot.holder.display_name} until ${s.slot.end.slice(11, 16)} UTC`);
  } else {
    parts.push('no driver');
  }
  if (s.next?.holder) parts.push(`next: ${s.next.holder.display_name} at ${s.next.start.slice(11, 16)} UTC`);
  return parts.join(' · ');
}

/** "watching: bob, Olga (observer)" — the driver is not repeated. */
export function watchersText(s: HardwareSession | null | undefined): string {
  if (!s || s.watchers.length === 0) return '';
  const driver = s.driver?.name ?? null;
  const names = s.watchers.filter((w) => !driver || w.name !== driver).map((w) => (w.role && w.role !== 'student' ? `${w.display_name} (${w.role})` : w.display_name));
  return names.length ? `watching: ${names.join(', ')}` : '';
}
