#include "mocart/respawn/respawn.hpp"

#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <ctime>
#include <optional>
#include <string>
#include <vector>

namespace mocart::respawn {

namespace {

int64_t clockUs(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

// One write() per line: a pipe takes up to PIPE_BUF bytes whole, so a record never interleaves with the child's
// output, which goes to the same supervisord log.
void writeLine(std::string line) {
  line += '\n';
  const char* p = line.data();
  size_t left = line.size();
  while (left > 0) {
    const ssize_t n = ::write(STDERR_FILENO, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // no log to write to: the respawning goes on regardless
    p += n;
    left -= static_cast<size_t>(n);
  }
}

ChildExit decode(pid_t pid, int status) {
  ChildExit e;
  e.pid = pid;
  e.signaled = WIFSIGNALED(status);
  e.code = WIFEXITED(status) ? WEXITSTATUS(status) : 0;
  e.signal = e.signaled ? WTERMSIG(status) : 0;
  return e;
}

bool isStopSignal(int sig) { return sig == SIGINT || sig == SIGTERM || sig == SIGHUP || sig == SIGQUIT; }

class Respawner {
 public:
  explicit Respawner(const Options& o) : options_(o), policy_(o.restart, o.crash_loop) {
    for (const auto& a : options_.command) argv_.push_back(const_cast<char*>(a.c_str()));
    argv_.push_back(nullptr);
  }

  int loop() {
    sigemptyset(&waited_);
    for (int s : {SIGCHLD, SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1, SIGUSR2}) sigaddset(&waited_, s);
    // An inherited SIG_IGN for SIGCHLD would have the kernel reap the child unseen.
    std::signal(SIGCHLD, SIG_DFL);
    sigprocmask(SIG_BLOCK, &waited_, &inherited_mask_);
    if (!spawn()) return 1;
    writeSpawn();
    while (true) {
      siginfo_t info{};
      const int sig = sigwaitinfo(&waited_, &info);
      if (sig < 0) continue;  // EINTR (a stop/continue): wait again
      if (sig == SIGCHLD) {
        if (const auto done = reap()) return *done;
      } else {
        forward(sig);
      }
    }
  }

 private:
  /// Forks and execs the program; its record is written by the caller (after the exit's, which comes first).
  bool spawn() {
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) {
      writeLine("respawn: cannot fork: " + std::string(std::strerror(errno)));
      return false;
    }
    if (pid == 0) exec(parent);
    child_ = pid;
    child_start_mono_ = clockUs(CLOCK_MONOTONIC);
    child_start_wall_ = clockUs(CLOCK_REALTIME);
    ++starts_;
    return true;
  }

  void writeSpawn() { writeLine(formatSpawn(child_start_wall_, child_, starts_)); }

  [[noreturn]] void exec(pid_t parent) {
    // The child must not outlive the respawner: supervisord would start another respawner, and a second copy.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);                  // the respawner died before the line above
    sigprocmask(SIG_SETMASK, &inherited_mask_, nullptr);  // the mask survives exec: give the program its own
    execvp(argv_[0], argv_.data());
    writeLine("respawn: cannot run " + options_.command[0] + ": " + std::strerror(errno));
    _exit(127);
  }

  /// The child's exit, if it was ours: respawned at once, or the respawner's exit status.
  std::optional<int> reap() {
    int status = 0;
    pid_t pid = 0;
    while ((pid = waitpid(-1, &status, WNOHANG)) > 0) {
      if (pid != child_) continue;
      const int64_t wall = clockUs(CLOCK_REALTIME), mono = clockUs(CLOCK_MONOTONIC);
      const ChildExit e = decode(pid, status);
      const double up_s = static_cast<double>(mono - child_start_mono_) / 1e6;
      child_ = 0;
      const Action a = stopping_ ? Action::kExit : policy_.onExit(e, mono);
      // The records are written after the fork, so that writing them costs the restart nothing; the exit's time is
      // when it was seen.
      const bool again = a == Action::kRespawn && spawn();
      writeLine(formatExit(wall, e, up_s));
      if (again) {
        writeSpawn();
        continue;
      }
      if (a == Action::kHoldBack) {
        writeLine(formatHeldBack(wall, policy_));
        return kExitHeldBack;
      }
      return a == Action::kRespawn ? 1 : shellStatus(e);  // kRespawn here: the fork failed
    }
    return std::nullopt;
  }

  void forward(int sig) {
    if (isStopSignal(sig)) stopping_ = true;
    if (child_ <= 0) return;
    kill(child_, sig);
    if (isStopSignal(sig)) writeLine(formatStop(clockUs(CLOCK_REALTIME), sig, child_));
  }

  Options options_;
  Policy policy_;
  std::vector<char*> argv_;
  sigset_t waited_{}, inherited_mask_{};
  pid_t child_ = 0;
  int64_t child_start_mono_ = 0, child_start_wall_ = 0;
  int64_t starts_ = 0;
  bool stopping_ = false;
};

}  // namespace

int run(const Options& options) {
  if (options.command.empty()) return 2;
  Respawner r(options);
  return r.loop();
}

}  // namespace mocart::respawn
