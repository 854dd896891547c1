// The PDF download: labd prints the report with headless Chromium; when it
// cannot (no Chromium on the server, every printer busy), its reason is shown
// instead of being saved as the file.
import { h, toast } from './dom';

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
