// mocart-respawn: runs one program and starts it again the moment it exits (docs/cart.md, "Restarts").
// supervisord runs one respawner per cart process and stays the control plane (start, stop, status, logs); the
// respawner does the restarting, because supervisord notices a child's exit only when its 1 s poll loop wakes.
#pragma once

#include "mocart/respawn/policy.hpp"

#include <string>
#include <vector>

namespace mocart::respawn {

struct Options {
  std::vector<std::string> command;  ///< the program and its arguments
  Restart restart = Restart::kUnexpected;
  CrashLoop crash_loop;
};

/// Runs options.command until the policy says stop, respawning it at once after each exit. Blocks in sigwaitinfo
/// (SIGCHLD and the stop signals): no timer, no polling. Writes a record (policy.hpp) of every spawn and exit to
/// stderr. SIGINT, SIGTERM, SIGHUP and SIGQUIT are forwarded to the child and end the respawner when the child has
/// exited, with its status (shellStatus); SIGUSR1 and SIGUSR2 are forwarded only. The child is killed (SIGKILL) if
/// the respawner dies. Returns the exit status: the child's (a stop, an exit the policy does not restart),
/// kExitHeldBack (a crash loop), or 1 (fork failed).
int run(const Options& options);

}  // namespace mocart::respawn
