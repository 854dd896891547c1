// ABSMC-NPID (`absmc_npid`), the nonlinear PID surface variant of Section 5.5,
// c1,i(e_i) = c1 (1 − exp(−a |e_i|)). It shares ABSMC-PID's implementation
// (class Absmc with AbsmcSurface::nonlinear_pid): law, equations, parameters
// and stability conditions are documented in absmc_pid.hpp.
//
// Control law (ABSMC-PID's, with the error-dependent c1,i):
//   c1,i(e_i) = c1 (1 − exp(−a |e_i|))                        (Section 5.5)
//   s    = ė + (c1 + c2) e + c1 c2 ∫e dt                      (3.20)
//   τ_eq = C q̇ + G + M (q̈_d − (c1 + c2) ė − c1 c2 e)        (3.28)
//   τ_sw = −M (k̂∘sign(s) + W s)                              (3.29)
//   τ    = τ_eq + τ_sw                                        (3.30)
//   dk̂/dt = Γ (|s| − ε k̂)                                    (3.27)
#pragma once

#include "robustlab/controllers/absmc_pid.hpp"
