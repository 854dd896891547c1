// Line plots as self-contained vector SVG for screen and print: nice ticks
// (ticks.hpp), a legend with line samples, lines told apart by dash pattern
// and width as well as colour (readable in grayscale), and events as
// labelled vertical lines.
#pragma once

#include "robustlab/lab/recorder.hpp"

#include <string>
#include <vector>

namespace rl::server::report {

struct PlotLine {
  std::string label;
  std::vector<double> t, y;  // already decimated; non-finite y breaks the line
  int style = 0;             // index into the line styles
};

struct PlotMarker {
  double t = 0;
  std::string tag;     // short, drawn at the top: "G1", "P1", "S2"
  bool strong = false;  // safety events: solid dark line instead of dashed grey
};

struct PlotSpec {
  std::string id;        // unique in the document (clip path ids)
  std::string quantity;  // y-axis title without unit: "q₁, q_d,1"
  std::string unit;      // "rad"
  std::vector<PlotLine> lines;
  std::vector<PlotMarker> markers;
  double t0 = 0, t1 = 1;
};

std::string svgPlot(const PlotSpec& spec);

// Rows to keep of [first, last) for `channel` so that the plot keeps every
// extreme: at most `buckets` (min, max) pairs in time order.
std::vector<std::size_t> minMaxRows(const lab::Recorder& rec, std::size_t channel, std::size_t first, std::size_t last,
                                    std::size_t buckets);

// A channel's rows [0, rows) decimated to `buckets` min–max pairs.
PlotLine decimatedLine(const lab::Recorder& rec, std::size_t channel, std::size_t rows, std::string label, int style,
                       std::size_t buckets = 500);

}  // namespace rl::server::report
