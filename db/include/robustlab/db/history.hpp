// The run history as a dashboard: tags and notes on runs, and a run list that
// filters by tag, controller, scenario, status and gain values and sorts by any
// metric (tables run_tags and run_notes, migration "0004-run-annotations").
#pragma once

#include "robustlab/db/database.hpp"

#include <map>
#include <string>
#include <vector>

namespace rl::db {

struct Annotations {
  std::vector<std::string> tags;  // sorted, unique
  std::string notes;
  std::string updatedAt;  // ISO 8601 UTC; empty when never annotated
};

// A condition on a starting gain: any entry of `name` compares with `value`.
struct GainFilter {
  std::string name;
  std::string op;  // "=", "<", ">", "<=", ">="
  double value = 0;
};

struct HistoryQuery {
  std::string scenario, controller, status, tag;
  std::vector<GainFilter> gains;
  // Each word must appear in the scenario, controller, a tag or the notes.
  std::vector<std::string> words;
  // "id" (newest first by default), "duration", or a metric name ("rmse", ...).
  std::string sort = "id";
  // For metrics: the joint (0-based), or -1 for the largest |value| over the joints.
  int joint = -1;
  bool ascending = false;
  int limit = 50;
  int offset = 0;
};

// Tags of at most kMaxTags, each 1..kMaxTagLength characters of [A-Za-z0-9 _.:+-];
// notes of at most kMaxNotes bytes. Checked by the API.
constexpr std::size_t kMaxTags = 20, kMaxTagLength = 40, kMaxNotes = 4000;

Annotations getAnnotations(Database& db, long long runId);
// Replaces the run's tags and notes; returns what is stored.
Annotations setAnnotations(Database& db, long long runId, std::vector<std::string> tags, const std::string& notes);
std::map<long long, Annotations> annotationsOf(Database& db, const std::vector<long long>& runIds);

// The ids of one page of runs matching `q`, in its order, and the total count.
std::vector<long long> historyIds(Database& db, const HistoryQuery& q, long long* total);

// Parses a search box: "smc k>2 lambda=10 tuned" → gain filters and words.
// Throws std::invalid_argument naming a malformed gain condition.
void parseSearch(const std::string& text, HistoryQuery& q);

}  // namespace rl::db
