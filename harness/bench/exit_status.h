// The exit statuses of slcbench and of every script (README.md, "Exit status"): one table, so a
// CI job or a shell loop can tell a failed measurement from a mistyped command.
#pragma once

namespace slc {
constexpr int kExitOk = 0;       // everything asked for was done
constexpr int kExitFailure = 1;  // a run or a check failed (a Vulkan error, validation messages, a regression)
constexpr int kExitUsage = 2;    // a usage error or bad input (an option, plan, scene or device that is not so);
                                 // nothing was written
constexpr int kExitPartial = 3;  // a results file was written, but some configurations failed or are missing

// The table as --help and the README show it.
inline constexpr const char* kExitStatusHelp =
    "Exit status: 0 ok; 1 a run or a check failed; 2 usage error or bad input (nothing written); "
    "3 partial results (a sweep or merge wrote its file, but some configurations failed or are missing).";
}  // namespace slc
