// What every mocart program exits with, and the error that means "an input is bad": shared by the file readers
// (files/) and the processes (bus/process.hpp's guardedMain maps them to exit codes).
#pragma once

#include <stdexcept>

namespace mocart {

/// Every mocart program's exit codes (docs/tools.md, Exit codes).
enum ExitCode : int {
  kExitOk = 0,      ///< done, and the verdict (if the program gives one) is good
  kExitFailed = 1,  ///< ran, and the verdict is bad (a difference, a lost message, a failed check) or a runtime error
  kExitUsage = 2,   ///< bad command line or bad configuration: nothing was done
  kExitInput = 3,   ///< an input is missing, unreadable or not what was expected (InputError)
};

/// An input (a log, a data file, a device) is missing, unreadable or not what the program needs: exit code 3.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace mocart
