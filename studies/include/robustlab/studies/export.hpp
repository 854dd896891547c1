// A stored study as CSV (one row per run) or JSON (the study and its runs).
//   CSV columns: index, point, plant, seed, the varied gains, the plant values,
//   status, t_end, conditions_hold, feasible, objective, each objective
//   (by label), each metric per joint ("settling_time.1"), violations.
#pragma once

#include "robustlab/db/studies.hpp"
#include "robustlab/lab/scenario.hpp"

#include <nlohmann/json.hpp>

#include <ostream>

namespace rl::studies {

// `lib`: the presets, for the objectives' labels and the axes' names.
void writeStudyCsv(db::StudyStore& store, const db::StudyRecord& study, const lab::ScenarioLibrary& lib,
                   std::ostream& out);
void writeStudyJson(db::StudyStore& store, const db::StudyRecord& study, std::ostream& out);

nlohmann::json studyJson(const db::StudyRecord& study);     // the study row (no runs)
nlohmann::json runJson(const db::StudyRunRecord& run);      // one run row

}  // namespace rl::studies
