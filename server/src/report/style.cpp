// The page around a report: screen and print stylesheets. Printing (Chromium's
// --print-to-pdf, or a browser's print dialog) uses @page for the paper size
// and keeps every figure and small table on one page.
#include "sections.hpp"
#include "text.hpp"

#include <chrono>
#include <ctime>

namespace rl::server::report {

namespace {

constexpr const char* kStyle = R"css(
:root { color-scheme: light; }
body { font-family: "DejaVu Sans", "Liberation Sans", Arial, sans-serif; color: #111; background: #fff;
       max-width: 52rem; margin: 1.5rem auto; padding: 0 1rem; font-size: 14px; line-height: 1.4; }
h1 { font-size: 1.55rem; margin: 0 0 0.2rem; }
h1 + .subtitle { font-size: 1.05rem; color: #333; margin: 0 0 1rem; }
h2 { font-size: 1.15rem; border-bottom: 1px solid #999; padding-bottom: 2px; margin: 1.4rem 0 0.5rem; }
h3 { font-size: 1rem; margin: 1rem 0 0.3rem; }
p { margin: 0.35rem 0; }
table { border-collapse: collapse; margin: 0.4rem 0 0.8rem; font-size: 0.92em; }
th, td { border: 1px solid #bbb; padding: 2px 7px; text-align: left; vertical-align: top; }
th { background: #f0f0f0; font-weight: 600; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
table.kv th { width: 11rem; }
table.wide { width: 100%; }
.muted { color: #555; }
.small { font-size: 0.85em; }
.verdict-ok { font-weight: 600; white-space: nowrap; }
.verdict-bad { font-weight: 700; text-decoration: underline; white-space: nowrap; }
.best { font-weight: 700; }
.status-bad { font-weight: 700; }
pre.law { font-family: "DejaVu Sans Mono", "Liberation Mono", monospace; font-size: 0.86em; background: #f6f6f6;
          border-left: 3px solid #777; padding: 0.5rem 0.7rem; white-space: pre-wrap; overflow-wrap: anywhere; }
.notes { white-space: pre-wrap; border: 1px solid #bbb; padding: 0.5rem 0.7rem; background: #fcfcfc; }
figure { margin: 0.6rem 0 1rem; }
figure svg { width: 100%; height: auto; display: block; }
figcaption { font-size: 0.88em; color: #222; margin-top: 0.2rem; }
.keep, figure, pre.law, table.kv, .summary, tr { break-inside: avoid; page-break-inside: avoid; }
h2, h3 { break-after: avoid; page-break-after: avoid; }
thead { display: table-header-group; }
footer { margin-top: 2rem; border-top: 1px solid #999; padding-top: 0.4rem; font-size: 0.82em; color: #444; }
@media print {
  body { max-width: none; margin: 0; padding: 0; font-size: 9.5pt; }
  a { color: inherit; text-decoration: none; }
  pre.law, th, .notes { background: none; }
  .noprint { display: none; }
}
)css";

}  // namespace

std::string pageStart(const std::string& title, Paper paper) {
  std::string out = "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
                    "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
                    "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; style-src 'unsafe-inline'\">"
                    "<meta name=\"generator\" content=\"RobustLab\"><title>" +
                    esc(title) + "</title><style>" + kStyle;
  out += paper == Paper::letter ? "@page { size: Letter; margin: 15mm 14mm; }" : "@page { size: A4; margin: 15mm 14mm; }";
  return out + "</style></head><body>\n";
}

std::string pageEnd() { return "</body></html>\n"; }

std::string isoNowUtc() {
  const auto now = std::chrono::system_clock::now();
  const auto secs = std::chrono::system_clock::to_time_t(now);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string readableTime(const std::string& iso) {
  // 2026-12-14T18:41:26.123Z → 2026-12-14 18:41 UTC
  if (iso.size() >= 16 && iso[4] == '-' && iso[10] == 'T' && (iso.back() == 'Z'))
    return iso.substr(0, 10) + " " + iso.substr(11, 5) + " UTC";
  return iso;
}

}  // namespace rl::server::report
