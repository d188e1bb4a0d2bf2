// mocart-respawn: the immediate restart each cart process runs under, under supervisord (docs/cart.md, Restarts).
//   mocart-respawn [--restart always|unexpected|never] [--crash-loop-exits N] [--crash-loop-window-s S] -- PROGRAM ...
#include "mocart/cli.hpp"
#include "mocart/respawn/respawn.hpp"

#include <string>
#include <vector>

int main(int argc, char** argv) {
  CLI::App app{"mocart-respawn: run PROGRAM, start it again the moment it exits, hold a crash loop back"};
  mocart::respawn::Options o;
  std::string restart = "unexpected";
  app.add_option("--restart", restart, "after which exits to start it again: always, unexpected (all but 0), never")
      ->check(CLI::IsMember({"always", "unexpected", "never"}));
  app.add_option("--crash-loop-exits", o.crash_loop.exits,
                 "this many exits within --crash-loop-window-s hold it back (exit 125) instead of a restart")
      ->check(CLI::Range(1, 100000));
  app.add_option("--crash-loop-window-s", o.crash_loop.window_s, "the crash loop's window, s")
      ->check(CLI::Range(0.001, 86400.0));
  app.add_option("command", o.command, "the program and its arguments (after --)")->required();
  MOCART_PARSE(app, argc, argv);
  o.restart = *mocart::respawn::parseRestart(restart);
  return mocart::respawn::run(o);
}
