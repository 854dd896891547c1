// The guardrail dialogs: starting with gains that fail a stability condition, and a live
// change that breaks one.
import { failing, needsConfirmation } from '../../lib/conditions';
import type { Condition, ConditionsResult } from '../../lib/types';
import { confirmDialog, h } from '../dom';

const list = (cs: Condition[]) => h('ul', { class: 'cond-list' }, cs.map((c) => h('li', { class: 'cond fails' }, h('span', { class: 'eq' }, c.equation), ' ', c.statement)));

/** Resolves true when Start may go on (no failing condition, or the user confirmed). */
export async function confirmStart(cond: ConditionsResult | null): Promise<boolean> {
  if (!needsConfirmation(cond)) return true;
  const fails = failing(cond);
  return confirmDialog(
    'Stability conditions fail',
    h('div', null, h('p', null, `These gains violate ${fails.length} stability condition${fails.length === 1 ? '' : 's'}. The conditions are sufficient, not necessary: the run may still converge, or it may diverge.`), list(fails)),
    'Start anyway',
    true,
  );
}

/** Resolves true when the user applies a live change that breaks `broken`. */
export function confirmLiveChange(name: string, next: number[], broken: Condition[]): Promise<boolean> {
  return confirmDialog(
    'This change breaks a stability condition',
    h('div', null, h('p', null, `Changing ${name} to ${next.join(', ')} during the run violates:`), list(broken), h('p', null, 'The run may diverge. Apply it anyway?')),
    'Apply anyway',
    true,
  );
}
