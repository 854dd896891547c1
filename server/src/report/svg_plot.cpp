#include "svg_plot.hpp"

#include "text.hpp"
#include "ticks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace rl::server::report {

namespace {

struct Style {
  const char* color;
  const char* dash;  // "" solid
  double width;
};

// Okabe–Ito colours (distinct for colour-blind readers) paired with dash
// patterns and widths that stay distinct in grayscale.
constexpr Style kStyles[] = {
    {"#0072B2", "", 1.5},           {"#D55E00", "7 3", 1.5},      {"#009E73", "1.6 2.4", 1.9},
    {"#CC79A7", "9 3 2 3", 1.5},    {"#E69F00", "14 4", 1.3},     {"#000000", "3 3", 1.1},
    {"#56B4E9", "9 2 2 2 2 2", 1.5}, {"#7F7F7F", "", 2.6},  {"#882255", "4 1.5", 1.6},
};
constexpr int kStyleCount = sizeof(kStyles) / sizeof(kStyles[0]);

const Style& styleOf(int i) { return kStyles[((i % kStyleCount) + kStyleCount) % kStyleCount]; }

std::string f1(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

std::string strokeAttrs(const Style& s) {
  std::string out = "stroke=\"" + std::string(s.color) + "\" stroke-width=\"" + f1(s.width) + "\"";
  if (*s.dash) out += " stroke-dasharray=\"" + std::string(s.dash) + "\"";
  return out;
}

// Rough width of a label in px at 11 px (for layout only).
double textWidth(const std::string& s) {
  double n = 0;
  for (unsigned char c : s)
    if ((c & 0xC0) != 0x80) n += 1;  // count code points
  return n * 6.1;
}

}  // namespace

std::vector<std::size_t> minMaxRows(const lab::Recorder& rec, std::size_t channel, std::size_t first, std::size_t last,
                                    std::size_t buckets) {
  std::vector<std::size_t> out;
  const std::size_t n = last > first ? last - first : 0;
  if (n <= 2 * buckets) {
    for (std::size_t r = first; r < last; ++r) out.push_back(r);
    return out;
  }
  for (std::size_t i = 0; i < buckets; ++i) {
    const std::size_t lo = first + n * i / buckets, hi = first + n * (i + 1) / buckets;
    if (lo >= hi) continue;
    std::size_t iMin = lo, iMax = lo;
    for (std::size_t r = lo; r < hi; ++r) {
      if (rec.at(r, channel) < rec.at(iMin, channel)) iMin = r;
      if (rec.at(r, channel) > rec.at(iMax, channel)) iMax = r;
    }
    out.push_back(std::min(iMin, iMax));
    if (iMin != iMax) out.push_back(std::max(iMin, iMax));
  }
  return out;
}

PlotLine decimatedLine(const lab::Recorder& rec, std::size_t channel, std::size_t rows, std::string label, int style,
                       std::size_t buckets) {
  PlotLine l;
  l.label = std::move(label);
  l.style = style;
  for (auto r : minMaxRows(rec, channel, 0, rows, buckets)) {
    l.t.push_back(rec.at(r, 0));
    l.y.push_back(rec.at(r, channel));
  }
  return l;
}

std::string svgPlot(const PlotSpec& spec) {
  const double W = 680, L = 64, R = 22, B = 36;
  // Legend rows (entries flow left to right, wrapping).
  struct Entry {
    double x, y;
    const PlotLine* line;
  };
  std::vector<Entry> legend;
  double lx = L, ly = 14;
  for (const auto& l : spec.lines) {
    const double w = 34 + textWidth(l.label) + 16;
    if (lx + w > W - R && lx > L) {
      lx = L;
      ly += 15;
    }
    legend.push_back({lx, ly, &l});
    lx += w;
  }
  const bool hasMarkers = !spec.markers.empty();
  const double T = ly + (hasMarkers ? 24 : 12);
  const double plotH = 170;
  const double H = T + plotH + B;

  double y0 = INFINITY, y1 = -INFINITY;
  for (const auto& l : spec.lines)
    for (double v : l.y)
      if (std::isfinite(v)) y0 = std::min(y0, v), y1 = std::max(y1, v);
  if (!(y1 >= y0)) y0 = -1, y1 = 1;
  const Axis ya = niceAxis(y0, y1, 6, true);
  const double t0 = spec.t0, t1 = spec.t1 > spec.t0 ? spec.t1 : spec.t0 + 1;
  const Axis xa = niceAxis(t0, t1, 9, false);
  auto X = [&](double t) { return L + (t - t0) / (t1 - t0) * (W - L - R); };
  auto Y = [&](double v) { return T + (ya.hi - v) / (ya.hi - ya.lo) * plotH; };

  std::ostringstream os;
  os << "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " << W << " " << f1(H) << "\" width=\"" << W
     << "\" height=\"" << f1(H) << "\" font-family=\"DejaVu Sans, Liberation Sans, Arial, sans-serif\" font-size=\"11\""
     << " role=\"img\" aria-label=\"" << esc(spec.quantity) << "\">";
  os << "<defs><clipPath id=\"clip-" << esc(spec.id) << "\"><rect x=\"" << L << "\" y=\"" << f1(T) << "\" width=\""
     << W - L - R << "\" height=\"" << plotH << "\"/></clipPath></defs>";
  // Grid and ticks.
  for (double v : ya.ticks) {
    const double y = Y(v);
    os << "<line x1=\"" << L << "\" x2=\"" << W - R << "\" y1=\"" << f1(y) << "\" y2=\"" << f1(y)
       << "\" stroke=\"#d9d9d9\" stroke-width=\"0.6\"/>";
    os << "<text x=\"" << L - 5 << "\" y=\"" << f1(y + 3.8) << "\" text-anchor=\"end\">" << ya.label(v) << "</text>";
  }
  for (double t : xa.ticks) {
    const double x = X(t);
    os << "<line x1=\"" << f1(x) << "\" x2=\"" << f1(x) << "\" y1=\"" << f1(T) << "\" y2=\"" << f1(T + plotH)
       << "\" stroke=\"#ececec\" stroke-width=\"0.6\"/>";
    os << "<line x1=\"" << f1(x) << "\" x2=\"" << f1(x) << "\" y1=\"" << f1(T + plotH) << "\" y2=\"" << f1(T + plotH + 4)
       << "\" stroke=\"#444\" stroke-width=\"0.8\"/>";
    os << "<text x=\"" << f1(x) << "\" y=\"" << f1(T + plotH + 16) << "\" text-anchor=\"middle\">" << xa.label(t)
       << "</text>";
  }
  os << "<rect x=\"" << L << "\" y=\"" << f1(T) << "\" width=\"" << W - L - R << "\" height=\"" << plotH
     << "\" fill=\"none\" stroke=\"#444\" stroke-width=\"0.8\"/>";
  if (ya.lo < 0 && ya.hi > 0)
    os << "<line x1=\"" << L << "\" x2=\"" << W - R << "\" y1=\"" << f1(Y(0)) << "\" y2=\"" << f1(Y(0))
       << "\" stroke=\"#9a9a9a\" stroke-width=\"0.8\"/>";
  // Axis titles.
  os << "<text x=\"" << f1((L + W - R) / 2) << "\" y=\"" << f1(H - 4) << "\" text-anchor=\"middle\">time t ["
     << esc(xa.unitWithFactor("s")) << "]</text>";
  const std::string yUnit = ya.unitWithFactor(spec.unit);
  os << "<text transform=\"translate(13," << f1(T + plotH / 2) << ") rotate(-90)\" text-anchor=\"middle\">"
     << esc(spec.quantity) << (yUnit.empty() ? "" : " [" + esc(yUnit) + "]") << "</text>";
  // Events: vertical lines with their tags in a lane above the plot.
  double lastTagX = -1e9;
  int lane = 0;
  for (const auto& m : spec.markers) {
    if (m.t < t0 || m.t > t1) continue;
    const double x = X(m.t);
    os << "<line x1=\"" << f1(x) << "\" x2=\"" << f1(x) << "\" y1=\"" << f1(T - 9) << "\" y2=\"" << f1(T + plotH) << "\" "
       << (m.strong ? "stroke=\"#222\" stroke-width=\"1.1\"" : "stroke=\"#777\" stroke-width=\"0.9\" stroke-dasharray=\"3 2\"")
       << "/>";
    lane = x - lastTagX < textWidth(m.tag) + 4 ? (lane + 1) % 2 : 0;
    lastTagX = x;
    os << "<text x=\"" << f1(x + 2) << "\" y=\"" << f1(T - 11 - 9 * lane) << "\" font-size=\"9.5\" fill=\"#222\">"
       << esc(m.tag) << "</text>";
  }
  // Lines (clipped to the plot area), broken at non-finite samples.
  for (const auto& l : spec.lines) {
    const Style& s = styleOf(l.style);
    std::string pts;
    auto flush = [&] {
      if (!pts.empty())
        os << "<polyline fill=\"none\" " << strokeAttrs(s) << " stroke-linejoin=\"round\" clip-path=\"url(#clip-"
           << esc(spec.id) << ")\" points=\"" << pts << "\"/>";
      pts.clear();
    };
    for (std::size_t i = 0; i < l.y.size() && i < l.t.size(); ++i) {
      if (!std::isfinite(l.y[i])) {
        flush();
        continue;
      }
      pts += f1(X(l.t[i])) + "," + f1(Y(l.y[i])) + " ";
    }
    flush();
  }
  // Legend.
  for (const auto& e : legend) {
    const Style& s = styleOf(e.line->style);
    os << "<line x1=\"" << f1(e.x) << "\" x2=\"" << f1(e.x + 28) << "\" y1=\"" << f1(e.y - 4) << "\" y2=\"" << f1(e.y - 4)
       << "\" " << strokeAttrs(s) << "/>";
    os << "<text x=\"" << f1(e.x + 33) << "\" y=\"" << f1(e.y) << "\">" << esc(e.line->label) << "</text>";
  }
  os << "</svg>";
  return os.str();
}

}  // namespace rl::server::report
