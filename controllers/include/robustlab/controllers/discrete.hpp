// Discrete-time updates shared by the controllers' internal integrators.
//
// Every adaptive law of the thesis family is the leaky law
//   ẋ = Γ (u − ε x)
// ((2.58) IADSC's k̂2, (3.27) ABSMC-PID's k̂, (3.74) the impedance law's k̂,
// (4.14) ABFTSMC's k̂ with u = |s|^(ρ+1), (A.58) Yang's η̂), advanced once per
// control period with u held over Ts. adaptiveLawStep() is the one place
// that does it; each controller's header names the method it uses and why.
#pragma once

#include <cmath>
#include <cstdint>

namespace rl::ctrl {

enum class AdaptiveStep : std::uint8_t {
  // The exact solution over Ts with u held (zero-order hold):
  //   x[k+1] = a x[k] + (1 − a) u / ε,  a = e^(−Γ ε Ts);  x + Γ Ts u for ε = 0.
  // Stable and sign-preserving for every Ts (0 < a < 1): x stays between x[k]
  // and u/ε. Equals forward Euler to first order in Γ ε Ts.
  exact,
  // x[k+1] = x[k] + Ts Γ (u − ε x[k]). Its factor 1 − Γ ε Ts turns negative
  // for Γ ε Ts > 1 (x alternates in sign) and unstable for Γ ε Ts > 2 (the
  // thesis's Γ = 100, ε = 1 at Ts = 48 ms gives −3.8). Kept for comparison
  // with published discrete implementations; no controller uses it.
  forward_euler,
};

// One step of ẋ = Γ (u − ε x) over Ts by `method`.
inline double adaptiveLawStep(AdaptiveStep method, double x, double u, double gamma, double eps, double Ts) noexcept {
  if (method == AdaptiveStep::forward_euler) return x + Ts * gamma * (u - eps * x);
  const double rate = gamma * eps * Ts;
  if (rate <= 0) return x + gamma * Ts * u;
  const double a = std::exp(-rate);
  return a * x + (-std::expm1(-rate)) * u / eps;
}

}  // namespace rl::ctrl
