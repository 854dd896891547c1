// The PDF download: labd prints the report with headless Chromium; when it
// cannot (no Chromium on the server, every printer busy), its reason is shown
// instead of being saved as the file, and so is a network failure.
import { apiErrorFrom, errorMessage } from '../lib/errors';
import { h, toast } from './dom';

/** Downloads a PDF report; on an error shows labd's reason (or that labd is unreachable) instead of saving it as the file. */
export async function downloadPdf(url: string, filename: string): Promise<void> {
  toast('Printing the PDF report…', 'info');
  let blob: Blob;
  try {
    const res = await fetch(url);
    if (!res.ok) throw apiErrorFrom(res.status, await res.text());
    blob = await res.blob();
  } catch (err) {
    toast(errorMessage(err, 'No PDF'), 'error');
    return;
  }
  const href = URL.createObjectURL(blob);
  const a = h('a', { href, download: filename });
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(href), 10000);
}
