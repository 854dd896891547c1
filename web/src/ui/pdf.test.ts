import { afterEach, describe, expect, it, vi } from 'vitest';

const toast = vi.fn();
vi.mock('./dom', () => ({ toast: (...a: unknown[]) => toast(...a), h: vi.fn() }));
const { downloadPdf } = await import('./pdf');

describe('downloadPdf', () => {
  afterEach(() => {
    vi.unstubAllGlobals();
    toast.mockReset();
  });

  it("shows labd's reason, not a file", async () => {
    vi.stubGlobal('fetch', vi.fn(async () => new Response('{"error":"unavailable","detail":"no Chromium on this server"}', { status: 503 })));
    await downloadPdf('/api/runs/1/report.pdf', 'r.pdf');
    expect(toast).toHaveBeenLastCalledWith('No PDF: no Chromium on this server.', 'error');
  });

  it('says so when labd cannot be reached (the fetch itself fails)', async () => {
    vi.stubGlobal('fetch', vi.fn(async () => Promise.reject(new TypeError('Failed to fetch'))));
    await expect(downloadPdf('/api/runs/1/report.pdf', 'r.pdf')).resolves.toBeUndefined();
    expect(toast).toHaveBeenLastCalledWith('No PDF: Cannot reach the lab server (labd). Is it running?', 'error');
  });

  it('a reply that is not JSON: the status in plain words', async () => {
    vi.stubGlobal('fetch', vi.fn(async () => new Response('<html>bad gateway</html>', { status: 502 })));
    await downloadPdf('/api/runs/1/report.pdf', 'r.pdf');
    expect(toast).toHaveBeenLastCalledWith('No PDF: The server failed (HTTP 502).', 'error');
  });
});
