// Declare-once parameters: validation, broadcasting, parsing, read/write.
#include "robustlab/controllers/registry.hpp"
#include "robustlab/controllers/smc.hpp"
#include "robustlab/sim/analytic_models.hpp"

#include <gtest/gtest.h>

using namespace rl::ctrl;

namespace {

TEST(Params, ValidationNamesTheProblemAndTheAllowedValues) {
  const auto& specs = Smc::describe().params;
  EXPECT_FALSE(validate(specs, 2, {{"k", {5}}, {"lambda", {3, 4}}}));
  auto e1 = validate(specs, 2, {{"kk", {5}}});
  ASSERT_TRUE(e1);
  EXPECT_EQ(e1->allowed, (std::vector<std::string>{"lambda", "k", "W", "D"}));
  auto e2 = validate(specs, 2, {{"k", {1, 2, 3}}});
  ASSERT_TRUE(e2);
  EXPECT_NE(e2->message.find("one per joint (2)"), std::string::npos) << e2->message;
  auto e3 = validate(specs, 2, {{"lambda", {0}}});  // Λ > 0: exclusive minimum
  ASSERT_TRUE(e3);
  EXPECT_NE(e3->message.find("(0, 10000]"), std::string::npos) << e3->message;
  auto e4 = validate(specs, 2, {{"D", {1, 1}}});
  ASSERT_TRUE(e4);
  EXPECT_NE(e4->message.find("scalar"), std::string::npos);
  EXPECT_TRUE(validate(specs, 2, {{"W", {std::nan("")}}}));
}

// Issue 17 #6 / #9: an out-of-range value is echoed exactly (100000.0001, not
// the 6-digit 100000), and integer parameters refuse fractions.
TEST(Params, RangeMessagesEchoTheValueAndIntegersAreWhole) {
  rl::ctrl::ParamSpec k;
  k.name = "k";
  k.unit = "N·m";
  k.max = 1e5;
  const auto err = rl::ctrl::checkRange(k, 100000.0001);
  ASSERT_TRUE(err);
  EXPECT_NE(err->find("'k' = 100000.0001 is out of range; allowed: [0, 100000] N·m"), std::string::npos) << *err;
  const auto typed = rl::ctrl::checkRange(k, 1e6, "1E+6");
  ASSERT_TRUE(typed);
  EXPECT_NE(typed->find("= 1E+6 is out of range"), std::string::npos) << *typed;
  rl::ctrl::ParamSpec n;
  n.name = "delay_steps";
  n.min = 1;
  n.max = 16;
  n.kind = rl::ctrl::ParamKind::integer;
  EXPECT_FALSE(rl::ctrl::checkRange(n, 3));
  const auto frac = rl::ctrl::checkRange(n, 2.5);
  ASSERT_TRUE(frac);
  EXPECT_NE(frac->find("not a whole number; allowed: whole numbers in [1, 16]"), std::string::npos) << *frac;
  // The controller that has one declares it so.
  const auto* abftsmc = rl::ctrl::findController("abftsmc");
  ASSERT_NE(abftsmc, nullptr);
  const auto* spec = rl::ctrl::findSpec(abftsmc->info.params, "delay_steps");
  ASSERT_NE(spec, nullptr);
  EXPECT_EQ(spec->kind, rl::ctrl::ParamKind::integer);
  EXPECT_TRUE(rl::ctrl::validate(abftsmc->info.params, 2, {{"delay_steps", {1.5}}}));
}

TEST(Params, ApplyBroadcastsAndReadsBack) {
  auto model = rl::sim::makeModel("two_link_point_mass");
  ControllerContext ctx{2, 5e-4, model, Vec::Constant(2, INFINITY)};
  auto c = makeController("smc", ctx, {{"k", {3}}, {"W", {10, 20}}});
  const auto p = c->params();
  EXPECT_EQ(p.at("k"), (std::vector<double>{3, 3}));
  EXPECT_EQ(p.at("W"), (std::vector<double>{10, 20}));
  EXPECT_EQ(p.at("lambda"), (std::vector<double>{10, 10}));  // default
  EXPECT_EQ(p.at("D"), (std::vector<double>{0}));
  EXPECT_THROW(makeController("smc", ctx, {{"k", {-1}}}), std::invalid_argument);
  EXPECT_THROW(makeController("nope", ctx), std::invalid_argument);
}

TEST(Params, EveryRegisteredControllerHasAUsableSchema) {
  for (const auto& e : registry()) {
    EXPECT_FALSE(e.info.params.empty()) << e.info.id;
    for (const auto& s : e.info.params) {
      EXPECT_FALSE(s.name.empty()) << e.info.id;
      EXPECT_FALSE(s.description.empty()) << e.info.id << "." << s.name;
      EXPECT_FALSE(s.equation.empty()) << e.info.id << "." << s.name;
      EXPECT_LE(s.min, s.max) << e.info.id << "." << s.name;
      EXPECT_FALSE(checkRange(s, s.defaultValue)) << e.info.id << "." << s.name << " default out of its range";
    }
  }
}

}  // namespace
