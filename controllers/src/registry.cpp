#include "robustlab/controllers/registry.hpp"

#include "robustlab/controllers/abftsmc.hpp"
#include "robustlab/controllers/absmc_pid.hpp"
#include "robustlab/controllers/absmc_impedance.hpp"
#include "robustlab/controllers/ctc.hpp"
#include "robustlab/controllers/iadsc.hpp"
#include "robustlab/controllers/ibsmc.hpp"
#include "robustlab/controllers/ibsmc_cartpole.hpp"
#include "robustlab/controllers/law_text.hpp"
#include "robustlab/controllers/park_chwa_csmc.hpp"
#include "robustlab/controllers/servo_direct.hpp"
#include "robustlab/controllers/smc.hpp"
#include "robustlab/controllers/yang_dob.hpp"
#include "robustlab/controllers/zhao_rftsc.hpp"

namespace rl::ctrl {

namespace {
std::vector<ControllerEntry> buildRegistry() {
  std::vector<ControllerEntry> r;
  r.push_back(entryFor<Smc>());
  r.push_back(entryFor<Ctc>());
  r.push_back(entryFor<Ibsmc>());
  r.push_back(entryFor<Iadsc>());
  r.push_back(entryFor<YangDob>());
  r.push_back(entryFor<AbsmcPid>());
  r.push_back(entryFor<AbsmcNpid>());
  r.push_back(entryFor<Abftsmc>());
  r.push_back(entryFor<ZhaoRftsc>());
  r.push_back(entryFor<AbsmcImpedance>());
  r.push_back(entryFor<ServoDirect>());
  r.push_back(entryFor<IbsmcCartpole>());
  r.push_back(entryFor<ParkChwaCsmc>());
  for (auto& e : r) e.info.lawText = headerLaw(e.info.id);
  return r;
}
}  // namespace

const std::vector<ControllerEntry>& registry() {
  static const std::vector<ControllerEntry> r = buildRegistry();
  return r;
}

}  // namespace rl::ctrl
