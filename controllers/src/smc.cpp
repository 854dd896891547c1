#include "robustlab/controllers/smc.hpp"

#include "robustlab/controllers/conditions.hpp"

namespace rl::ctrl {

namespace {
const std::vector<ParamField<SmcParams>>& table() {
  static const std::vector<ParamField<SmcParams>> t = {
      jointParam(&SmcParams::lambda, {.name = "lambda", .symbol = "Λ", .unit = "1/s", .defaultValue = 10, .min = 0,
                                      .max = 1e4, .minExclusive = true, .tunable = true,
                                      .description = "slope of the sliding surface s = ė + Λe", .equation = "(2.35)"}),
      jointParam(&SmcParams::k, {.name = "k", .symbol = "k", .unit = "rad/s²", .defaultValue = 8, .min = 0, .max = 1e5,
                                 .tunable = true, .description = "switching gain of k∘sign(s)", .equation = "(2.34)"}),
      jointParam(&SmcParams::W, {.name = "W", .symbol = "W", .unit = "1/s", .defaultValue = 100, .min = 0, .max = 1e5,
                                 .tunable = true, .description = "proportional reaching gain of W s",
                                 .equation = "(2.34)"}),
      scalarParam(&SmcParams::D, {.name = "D", .symbol = "D", .unit = "rad/s", .defaultValue = 0, .min = 0, .max = 10,
                                  .tunable = true,
                                  .description = "boundary layer: sign(s) → s/(|s| + D); 0 = the exact sign",
                                  .equation = "not in the thesis"}),
  };
  return t;
}
}  // namespace

const ControllerInfo& Smc::describe() {
  static const ControllerInfo info{"smc", "Conventional sliding mode control", "(2.34), (2.35), (2.80)",
                                   "τ = C q̇ + G + M (q̈d − Λė − k∘sign(s) − W s),  s = ė + Λe", specsOf(table())};
  return info;
}

Smc::Smc(const ControllerContext& ctx)
    : ControllerBase(ctx, table(), describe()),
      data_(ctx.nominal->makeData()),
      e_(Vec::Zero(ctx.dof)),
      ed_(Vec::Zero(ctx.dof)),
      s_(Vec::Zero(ctx.dof)),
      v_(Vec::Zero(ctx.dof)) {}

std::vector<ConditionResult> Smc::conditions() const {
  const auto& p = params_;
  return {greaterThan("lambda_pos", "(2.35)", "Λ > 0 (stable sliding surface)", p.lambda, 0),
          greaterThan("k_pos", "(2.34)", "k > 0 (reaching condition; k must exceed the uncertainty bound)", p.k, 0),
          atLeast("W_nonneg", "(2.34)", "W ≥ 0", p.W, 0)};
}

std::vector<SignalSpec> Smc::signals() const {
  std::vector<SignalSpec> out;
  addJointSignals(out, ctx_.dof, "s", "rad/s", "sliding variable s = ė + Λe (2.35)");
  return out;
}

void Smc::reset(const ControlInput&) { state_ = {}; }

ControlStatus Smc::compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept {
  const auto& p = params_;
  e_ = in.q - in.q_d;
  ed_ = in.qd - in.qd_d;
  s_ = ed_ + p.lambda.cwiseProduct(e_);
  for (int i = 0; i < ctx_.dof; ++i)
    v_[i] = in.qdd_d[i] - p.lambda[i] * ed_[i] - p.k[i] * smoothSign(s_[i], p.D) - p.W[i] * s_[i];
  ctx_.nominal->computeMassMatrix(in.q, *data_);
  ctx_.nominal->computeBias(in.q, in.qd, *data_);
  tau.noalias() = data_->M * v_;
  tau += data_->h;
  for (int i = 0; i < ctx_.dof; ++i) signals[static_cast<std::size_t>(i)] = s_[i];
  return tau.allFinite() ? ControlStatus::ok : ControlStatus::non_finite;
}

}  // namespace rl::ctrl
