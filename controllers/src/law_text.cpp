#include "robustlab/controllers/law_text.hpp"

#include <map>
#include <vector>

namespace rl::ctrl {

namespace {

struct EmbeddedHeader {
  std::string_view stem, text;
};

constexpr EmbeddedHeader kHeaders[] = {
#include "law_headers.inc"
};

std::vector<std::string_view> lines(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i <= s.size()) {
    const auto j = s.find('\n', i);
    const auto end = j == std::string_view::npos ? s.size() : j;
    out.push_back(s.substr(i, end - i));
    if (j == std::string_view::npos) break;
    i = j + 1;
  }
  return out;
}

bool blank(std::string_view text) { return text.find_first_not_of(" \t\r") == std::string_view::npos; }
bool indented(std::string_view text) { return text.size() > 2 && text.substr(0, 2) == "  " && !blank(text); }

}  // namespace

std::string lawFromHeaderText(std::string_view header) {
  // The leading comment, as text after "//" with one space removed.
  std::vector<std::string_view> comment;
  for (auto line : lines(header)) {
    if (line.substr(0, 2) != "//") break;
    line.remove_prefix(2);
    if (!line.empty() && line.front() == ' ') line.remove_prefix(1);
    while (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    comment.push_back(line);
  }
  // Paragraphs, and the first one that has a "Control law" line.
  std::size_t begin = 0;
  while (begin < comment.size()) {
    std::size_t end = begin;
    while (end < comment.size() && !blank(comment[end])) ++end;
    bool hasLaw = false;
    for (std::size_t i = begin; i < end; ++i) hasLaw = hasLaw || comment[i].starts_with("Control law");
    if (hasLaw) {
      std::string out;
      for (std::size_t i = begin; i < end; ++i) {
        const bool keep = indented(comment[i]) || comment[i].starts_with("Control law") ||
                          (i + 1 < end && indented(comment[i + 1]));
        if (!keep) continue;
        out.append(comment[i]);
        out += '\n';
      }
      return out;
    }
    begin = end + 1;
  }
  return {};
}

const std::string& headerLaw(std::string_view controllerId) {
  static const std::map<std::string, std::string, std::less<>> laws = [] {
    std::map<std::string, std::string, std::less<>> m;
    for (const auto& h : kHeaders) m.emplace(std::string(h.stem), lawFromHeaderText(h.text));
    return m;
  }();
  static const std::string none;
  auto it = laws.find(controllerId);
  return it == laws.end() ? none : it->second;
}

}  // namespace rl::ctrl
