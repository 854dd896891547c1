// The report's parts: ticks a reader can use, numbers without exponents,
// plots that survive grayscale printing, events of every kind labelled, and
// the fields other features add shown when present and absent otherwise.
#include "model.hpp"
#include "report_fixture.hpp"
#include "svg_plot.hpp"
#include "text.hpp"
#include "ticks.hpp"

#include "robustlab/lab/metric_defs.hpp"
#include "robustlab/lab/metrics.hpp"

#include <gtest/gtest.h>

#include <regex>
#include <set>

namespace {

using namespace rl::server::report;
using namespace report_test;

TEST(Ticks, NiceStepsCoverTheDataAndEndOnTicks) {
  const Axis a = niceAxis(-0.0008718, 0.00031, 6, true);
  EXPECT_EQ(a.exponent, -3);
  ASSERT_GE(a.ticks.size(), 3u);
  EXPECT_LE(a.ticks.size(), 6u);
  EXPECT_LE(a.lo, -0.0008718);
  EXPECT_GE(a.hi, 0.00031);
  EXPECT_DOUBLE_EQ(a.ticks.front(), a.lo);  // the axis ends are ticks: no clipped or missing last tick
  EXPECT_DOUBLE_EQ(a.ticks.back(), a.hi);
  for (double t : a.ticks) {
    const std::string l = a.label(t);
    EXPECT_EQ(l.find('e'), std::string::npos) << l;
    EXPECT_LE(l.size(), 7u) << l;
  }
  EXPECT_EQ(a.unitWithFactor("rad"), "10⁻³ rad");
  // Same decimals on every label; no "−0".
  const Axis b = niceAxis(-1.3, 2.6, 6, true);
  std::set<std::size_t> decimals;
  for (double t : b.ticks) {
    const auto l = b.label(t);
    decimals.insert(l.find('.') == std::string::npos ? 0 : l.size() - l.find('.') - 1);
    EXPECT_NE(l, "−0.0");
  }
  EXPECT_EQ(decimals.size(), 1u);
  EXPECT_EQ(b.exponent, 0);
}

TEST(Ticks, TimeAxisKeepsItsRangeAndItsLastTick) {
  const Axis t = niceAxis(0, 5.0, 9, false);
  EXPECT_DOUBLE_EQ(t.lo, 0);
  EXPECT_DOUBLE_EQ(t.hi, 5.0);
  EXPECT_DOUBLE_EQ(t.ticks.back(), 5.0);
  EXPECT_EQ(t.label(5.0), "5");
  const Axis u = niceAxis(0, 4.999999999, 9, false);  // float end of a 5 s run
  EXPECT_DOUBLE_EQ(u.ticks.back(), 5.0);
  const Axis big = niceAxis(0, 36000, 6, true);
  EXPECT_EQ(big.exponent, 3);
  EXPECT_EQ(big.label(20000), "20");
}

TEST(Numbers, ReadableWithoutExponentNotation) {
  EXPECT_EQ(num(0.012346), "0.01235");
  EXPECT_EQ(num(-8.718e-4), "−8.718×10⁻⁴");
  EXPECT_EQ(num(1234.5678), "1235");
  EXPECT_EQ(num(2.0), "2");
  EXPECT_EQ(num(9.99996e-5), "1×10⁻⁴");
  EXPECT_EQ(num(std::nan("")), "–");
  EXPECT_EQ(exact(0.0005), "0.0005");
  EXPECT_EQ(exact(1e-7), "1×10⁻⁷");
  EXPECT_EQ(values(json::array({8, 12.5})), "8, 12.5");
}

TEST(PlainWords, InternalSpecificationReferencesAreLeftOut) {
  EXPECT_EQ(plain("the two-link point-mass arm (SPEC 2.1) goes"), "the two-link point-mass arm goes");
  EXPECT_EQ(plain("arm (SPEC 2.1, J1 = J2 = 5 kg·m²). The"), "arm (J1 = J2 = 5 kg·m²). The");
  EXPECT_EQ(plain("(joints 1R, 4R, 7R; SPEC 2.4) driven"), "(joints 1R, 4R, 7R) driven");
  EXPECT_EQ(plain("servos (SPEC 2.6: P loop with k_p = 23)"), "servos (P loop with k_p = 23)");
  EXPECT_EQ(plain("is not physical; SPEC 4). Torques"), "is not physical). Torques");
  EXPECT_EQ(plain("(2.5)–(2.30), (2.17) corrected per SPEC 3"), "(2.5)–(2.30), (2.17)");
  EXPECT_EQ(plain("(A.76), SPEC 3"), "(A.76)");
  EXPECT_EQ(plain("SPEC 3"), "");
  EXPECT_EQ(plain("no reference here"), "no reference here");
}

TEST(Plot, VectorLinesDistinctWithoutColourAndEventsTagged) {
  PlotSpec spec;
  spec.id = "t";
  spec.quantity = "q1, qd1";
  spec.unit = "rad";
  spec.t0 = 0;
  spec.t1 = 2;
  for (int s = 0; s < 3; ++s) {
    PlotLine l;
    l.label = "line " + std::to_string(s);
    l.style = s;
    for (int i = 0; i <= 100; ++i) {
      l.t.push_back(i * 0.02);
      l.y.push_back(std::sin(i * 0.1 + s) * 1e-3);
    }
    spec.lines.push_back(l);
  }
  spec.markers = {{0.5, "G1", false}, {1.5, "S1", true}};
  const std::string svg = svgPlot(spec);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("viewBox"), std::string::npos);
  // Three lines, three different dash patterns (solid, dashed, dotted): grayscale-safe.
  std::set<std::string> dashes;
  // Each line's tag, then its dash pattern ("" for solid) wherever the attribute stands in the tag.
  const std::regex poly("<polyline[^>]*>"), dash("stroke-dasharray=\"([^\"]*)\"");
  int lines = 0;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), poly); it != std::sregex_iterator(); ++it) {
    const std::string tag = it->str();
    if (tag.find("points=") == std::string::npos) continue;
    ++lines;
    std::smatch m;
    dashes.insert(std::regex_search(tag, m, dash) ? m[1].str() : std::string());
  }
  EXPECT_EQ(lines, 3);
  EXPECT_EQ(dashes.size(), 3u);
  EXPECT_NE(svg.find(">G1</text>"), std::string::npos);
  EXPECT_NE(svg.find(">S1</text>"), std::string::npos);
  EXPECT_NE(svg.find("10⁻³ rad"), std::string::npos);
  EXPECT_EQ(svg.find("e-0"), std::string::npos);
  EXPECT_NE(svg.find("time t [s]"), std::string::npos);
}

TEST(Events, EveryKindGetsATagAndPlainWords) {
  const json d = {
      {"events", json::array({{{"t", 1.0}, {"name", "k"}, {"old", {8, 8}}, {"new", {12, 12}}, {"by", "ana"}},
                              {{"t", 1.0}, {"name", "W"}, {"old", {100, 100}}, {"new", {50, 50}}},
                              {{"t", 2.5}, {"kind", "safety"}, {"type", "saturation"}, {"joint", 1}, {"duration", 0.61},
                               {"safety", true}},
                              {{"t", 3.0}, {"kind", "bus"}, {"message", "retry on servo 2"}}})}};
  const auto events = collectEvents(d, nullptr, 5);
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[0].tag, "G1");
  EXPECT_EQ(events[1].tag, "G1");  // the same instant: one tag
  EXPECT_EQ(events[0].who, "ana");
  EXPECT_EQ(events[0].what, "k: 8, 8 → 12, 12");
  EXPECT_EQ(events[2].tag, "S1");
  EXPECT_TRUE(events[2].strong);
  EXPECT_NE(events[2].what.find("saturation"), std::string::npos);
  EXPECT_NE(events[2].what.find("joint 2"), std::string::npos);
  EXPECT_EQ(events[3].tag, "E1");
  EXPECT_EQ(events[3].what, "retry on servo 2");
}

TEST(MetricDefinitions, EveryComputedMetricIsDefinedOnce) {
  std::set<std::string> names;
  for (const auto& d : rl::lab::metricDefs()) {
    EXPECT_TRUE(names.insert(std::string(d.name)).second) << d.name;
    EXPECT_FALSE(d.definition.empty()) << d.name;
    EXPECT_FALSE(d.label.empty()) << d.name;
  }
  for (const auto& n : rl::lab::metricNames()) EXPECT_TRUE(names.count(n)) << n << " has no definition in metric_defs.cpp";
  EXPECT_EQ(rl::lab::metricUnit(*rl::lab::findMetricDef("tv"), "m", "N"), "N");
  EXPECT_EQ(rl::lab::metricUnit(*rl::lab::findMetricDef("rmse"), "rad", "N·m"), "rad");
  EXPECT_EQ(rl::lab::metricUnit(*rl::lab::findMetricDef("settling_time"), "rad", "N·m"), "s");
}

TEST(MetricDefinitions, DocsListTheTable) {
  const std::string doc = readFile(std::string(ROBUSTLAB_SOURCE_DIR) + "/docs/metrics.md");
  const std::string begin = "<!-- metrics:begin -->\n", end = "<!-- metrics:end -->";
  const auto a = doc.find(begin), b = doc.find(end);
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  EXPECT_EQ(doc.substr(a + begin.size(), b - a - begin.size()), rl::lab::metricDefsMarkdown())
      << "regenerate the block of docs/metrics.md with: labctl metrics --markdown";
}

}  // namespace
