// Command-line entry points of the hardware layer, wired into
// `labctl hw scan|emulate|calibrate` (argv[0] is the subcommand name):
//
//   labctl hw scan --port PATH [--baud B[,B...]|all] [--ids FIRST-LAST] [--timeout-ms N]
//                  [--usb-latency-ms MS] [--json]
//   labctl hw setup --port PATH --id ID [--new-id NEW] [--baud B] [--return-delay US] [--from-baud B0]
//   labctl hw emulate --link PATH [--baud B] [--ids 1,2,3] [--model rx28|rx64] [--factory]
//                     [--return-delay US] [--arm none|cool3] [--payload KG] [--load-inertia KGM2]
//                     [--echo] [--usb-latency-ms MS] [--silent IDS] [--stuck-torque IDS]
//                     [--drop P] [--bad-checksum P] [--corrupt P]
//                     [--garbage P] [--seed N] [--torque-on]
//   labctl hw calibrate --port PATH [--config FILE] [--out FILE] [--step RAD]
//                       [--duration S] [--repeats N] [--usb-latency-ms MS] [--json]
//   labctl hw driver   (internal: the hardware driver process on fds 3 and 4; labd starts it)
//
// Exit codes: 0 success, 2 bad input (the message names the option and what
// is allowed), 1 anything else (port or bus failure).
#pragma once

namespace rl::hw {

// argv[0] = "hw"; dispatches on argv[1].
int runHwCommand(int argc, char** argv);
// argv[0] = the subcommand name.
int runScanCommand(int argc, char** argv);
int runEmulatorCommand(int argc, char** argv);
int runCalibrateCommand(int argc, char** argv);
int runSetupCommand(int argc, char** argv);

}  // namespace rl::hw
