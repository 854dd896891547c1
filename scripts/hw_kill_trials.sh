#!/usr/bin/env bash
# The driver process's safety, at the count the issue asks for: SIGKILL,
# SIGSEGV and SIGABRT of the process that holds the arm's lease, 10 trials
# each (CI runs 3), against the emulated arm over a pseudo-terminal; every
# trial must read TORQUE_ENABLE = 0 back from all three servos within 2 s.
# Prints "torque confirmed off in N of N trials, slowest … s" per signal.
#
#   scripts/hw_kill_trials.sh [BUILD_DIR] [TRIALS]    (defaults: build, 10)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
trials=${2:-10}
if [[ ! -x "$build/bin/test_hardware" ]]; then
  echo "hw_kill_trials: $build/bin/test_hardware not found; build first (scripts/test.sh or cmake --build $build)" >&2
  exit 2
fi
ROBUSTLAB_KILL_TRIALS=$trials "$build/bin/test_hardware" --gtest_filter='DriverProcess.Sig*'
