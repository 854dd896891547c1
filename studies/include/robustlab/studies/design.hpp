// A study's design expanded into runs. Run `index` is the triple
//   (gain point, plant sample, noise seed),  index = (point · plants + plant) · seeds + seed,
// so every run is a pure function of the study and its index: shards and
// workers can run any subset in any order and get the same results.
// Plant samples are shared by every gain point (common random numbers), so
// gain points are compared on the same plants.
#pragma once

#include "robustlab/studies/study.hpp"

#include <nlohmann/json.hpp>

namespace rl::studies {

struct RunKey {
  long long index = 0, point = 0, plant = 0;
  std::uint64_t seed = 0;
};

class Design {
 public:
  Design(const Study& study, const lab::Scenario& scenario);

  long long size() const { return points() * plants() * seedCount(); }
  long long points() const { return static_cast<long long>(gainRows_.size()); }
  long long plants() const { return static_cast<long long>(plantRows_.size()); }
  long long seedCount() const { return static_cast<long long>(seeds_.size()); }
  RunKey key(long long index) const;

  const lab::Scenario& scenario() const { return scenario_; }
  const Study& study() const { return study_; }
  // The gains of a point: the study's fixed gains with the varied ones over them.
  ctrl::ParamValues gains(long long point) const;
  nlohmann::json gainJson(long long point) const;    // {axis name: value}
  nlohmann::json plantJson(long long plant) const;   // {axis name: value}
  const std::vector<double>& gainRow(long long point) const { return gainRows_[static_cast<std::size_t>(point)]; }
  const std::vector<double>& plantRow(long long plant) const { return plantRows_[static_cast<std::size_t>(plant)]; }
  bool variesPlant() const { return !study_.plants.vary.empty(); }
  // The preset with plant sample `plant` applied (a copy; throws StudyError).
  lab::Scenario plantScenario(long long plant) const;

 private:
  const Study& study_;
  const lab::Scenario& scenario_;
  std::vector<std::vector<double>> gainRows_, plantRows_;
  std::vector<std::uint64_t> seeds_;
  ctrl::ParamValues base_;  // fixed gains, per-joint ones expanded where a joint is varied
};

// Applies plant values (one per axis) to a preset (used by the tuner's robust mode too).
lab::Scenario applyPlant(const lab::Scenario& s, const std::vector<PlantAxis>& axes, const std::vector<double>& values);
// The gains with the varied values over `base` (expanded per joint where needed).
ctrl::ParamValues applyGains(const ctrl::ParamValues& base, const std::vector<GainAxis>& axes,
                             const std::vector<double>& values);
// `fixed` with every per-joint gain that an axis varies joint by joint expanded
// to the preset's values for the other joints.
ctrl::ParamValues expandedBase(const Study& study, const lab::Scenario& s, const std::vector<GainAxis>& axes);

}  // namespace rl::studies
