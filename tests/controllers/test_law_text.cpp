// The law each controller's header states (law_text.hpp): every registered
// controller has one, it is the header's own text, and it reads as a law.
#include "robustlab/controllers/law_text.hpp"
#include "robustlab/controllers/registry.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace {

using namespace rl::ctrl;

std::string readHeader(const std::string& id) {
  std::ifstream in(std::string(ROBUSTLAB_SOURCE_DIR) + "/controllers/include/robustlab/controllers/" + id + ".hpp");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(LawText, TakesTheLawParagraphWithoutItsProse) {
  const std::string header =
      "// A controller.\n"
      "//\n"
      "// Variables:\n"
      "//   e = q − q_d                     (1.1)\n"
      "// Control law:\n"
      "//   τ = −k e                        (1.2)\n"
      "// with k from the preset (an aside that is left out).\n"
      "//\n"
      "// Parameters: k.\n"
      "#pragma once\n"
      "// Control law: not in the leading comment\n";
  EXPECT_EQ(lawFromHeaderText(header),
            "Variables:\n  e = q − q_d                     (1.1)\nControl law:\n  τ = −k e                        (1.2)\n");
  EXPECT_EQ(lawFromHeaderText("// No law here.\n//   x = 1\n#pragma once\n"), "");
}

TEST(LawText, EveryRegisteredControllerStatesItsLawInItsHeader) {
  for (const auto& e : registry()) {
    SCOPED_TRACE(e.info.id);
    const auto& law = e.info.lawText;
    ASSERT_FALSE(law.empty()) << "controllers/include/robustlab/controllers/" << e.info.id
                              << ".hpp has no paragraph with a 'Control law' line";
    EXPECT_EQ(law, headerLaw(e.info.id));
    // Each line is the header's text, in order.
    const std::string header = readHeader(e.info.id);
    std::istringstream lines(law);
    std::string line;
    std::size_t at = 0;
    int count = 0;
    while (std::getline(lines, line)) {
      const auto found = header.find("// " + line + "\n", at);
      ASSERT_NE(found, std::string::npos) << "not in the header (or out of order): " << line;
      at = found;
      ++count;
    }
    EXPECT_GE(count, 1);
    // Plain words for a report: no internal references.
    EXPECT_EQ(law.find("SPEC"), std::string::npos) << law;
  }
}

TEST(LawText, TheThesisControllersCiteTheirEquations) {
  for (const char* id : {"smc", "ibsmc", "iadsc", "absmc_pid", "absmc_npid", "abftsmc", "zhao_rftsc", "yang_dob",
                         "absmc_impedance", "ibsmc_cartpole", "park_chwa_csmc"}) {
    const auto* e = findController(id);
    ASSERT_NE(e, nullptr) << id;
    EXPECT_NE(e->info.lawText.find("("), std::string::npos) << id;
    EXPECT_TRUE(e->info.lawText.find("(2.") != std::string::npos || e->info.lawText.find("(3.") != std::string::npos ||
                e->info.lawText.find("(4.") != std::string::npos || e->info.lawText.find("(A.") != std::string::npos)
        << id << ": " << e->info.lawText;
  }
}

}  // namespace
