// The author's notes of a run (printed in its report) and the PDF download,
// whose failure (no Chromium on the server, busy) is shown as its reason.
import { api } from '../api';
import { h, toast } from './dom';

/** Opens a dialog to read and edit the run's notes; saves them with PUT /api/runs/{id}/annotations (tags kept). */
export async function notesDialog(id: number): Promise<void> {
  let current = '';
  try {
    current = (await api.notes(id)).notes;
  } catch (e) {
    toast(`Could not read the notes of run ${id}: ${(e as Error).message}`, 'error');
    return;
  }
  const area = h('textarea', { class: 'notes-text', rows: 10, maxlength: 4000, 'aria-label': `Notes of run ${id}`, 'data-testid': 'notes-text' });
  area.value = current;
  const save = h('button', { type: 'button', class: 'btn btn-primary', 'data-action': 'save-notes' }, 'Save');
  const cancel = h('button', { type: 'button', class: 'btn', 'data-action': 'cancel' }, 'Cancel');
  const dlg = h(
    'dialog',
    { class: 'dialog', 'aria-labelledby': 'notes-title' },
    h('h2', { id: 'notes-title' }, `Notes of run ${id}`),
    h('p', { class: 'hint' }, 'Your observations, printed in the run’s report (HTML and PDF).'),
    area,
    h('div', { class: 'dialog-actions' }, cancel, save),
  );
  document.body.appendChild(dlg);
  const close = () => {
    dlg.close();
    dlg.remove();
  };
  cancel.addEventListener('click', close);
  dlg.addEventListener('cancel', (e) => {
    e.preventDefault();
    close();
  });
  save.addEventListener('click', async () => {
    save.disabled = true;
    try {
      await api.setNotes(id, area.value);
      toast(`Notes of run ${id} saved`, 'ok');
      close();
    } catch (e) {
      toast(`Notes not saved: ${(e as Error).message}`, 'error');
      save.disabled = false;
    }
  });
  dlg.showModal();
  area.focus();
}

/** Downloads a PDF report; on an error shows labd's reason instead of saving it as the file. */
export async function downloadPdf(url: string, filename: string): Promise<void> {
  toast('Printing the PDF report…', 'info');
  const res = await fetch(url);
  if (!res.ok) {
    let reason = `${res.status} ${res.statusText}`;
    try {
      const j = (await res.json()) as { detail?: string };
      if (j.detail) reason = j.detail;
    } catch {
      /* not JSON: keep the status */
    }
    toast(`No PDF: ${reason}`, 'error');
    return;
  }
  const blob = await res.blob();
  const href = URL.createObjectURL(blob);
  const a = h('a', { href, download: filename });
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(href), 10000);
}
