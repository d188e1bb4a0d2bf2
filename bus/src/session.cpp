#include "mocart/session.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/process.hpp"

#include <spdlog/spdlog.h>
#include <mocart/cart_session_t.hpp>

#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace mocart {

namespace {
std::string sessionFile(const std::string& dir) { return dir + "/session"; }
}  // namespace

std::string stateDir() {
  const char* d = std::getenv("MOCART_STATE_DIR");
  return d ? std::string(d) : std::string();
}

std::string formatSession(const CartSession& s) {
  return "cart=" + s.cart + "\nsession_id=" + s.session_id + "\nstart_utime=" + std::to_string(s.start_utime) + "\n";
}

std::optional<CartSession> parseSession(const std::string& text) {
  CartSession s;
  bool id = false, start = false;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) return std::nullopt;
    const std::string k = line.substr(0, eq), v = line.substr(eq + 1);
    if (k == "cart") {
      s.cart = v;
    } else if (k == "session_id") {
      s.session_id = v, id = !v.empty();
    } else if (k == "start_utime") {
      char* end = nullptr;
      s.start_utime = std::strtoll(v.c_str(), &end, 10);
      start = !v.empty() && *end == '\0' && s.start_utime > 0;
    } else {
      return std::nullopt;
    }
  }
  if (!id || !start) return std::nullopt;
  return s;
}

std::optional<CartSession> readSavedSession(const std::string& state_dir) {
  if (state_dir.empty()) return std::nullopt;
  std::ifstream f(sessionFile(state_dir));
  if (!f) return std::nullopt;
  std::stringstream ss;
  ss << f.rdbuf();
  auto s = parseSession(ss.str());
  if (!s) {
    throw InputError(sessionFile(state_dir) +
                     ": not a session file (expected lines cart=, session_id=, start_utime=<us since epoch>)");
  }
  s->rejoined = true;
  return s;
}

void saveSession(const std::string& state_dir, const CartSession& s) {
  // Per process: the processes of one host join at the same moment and each keeps the (same) session.
  const std::string path = sessionFile(state_dir), tmp = path + "." + std::to_string(::getpid()) + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    f << formatSession(s);
    f.flush();
    if (!f) throw InputError(tmp + ": cannot write the session file");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw InputError(path + ": cannot rename " + tmp + " to it");
}

std::optional<CartSession> joinSession(lcm::LCM& bus, double timeout_s) {
  const std::string dir = stateDir();
  if (auto saved = readSavedSession(dir)) {
    spdlog::info("rejoining session {} of cart {} (kept in {})", saved->session_id, saved->cart, dir);
    return saved;
  }
  struct Listener {
    std::optional<CartSession> got;
    int64_t bad = 0;
    void on(const lcm::ReceiveBuffer* rb, const std::string&) {
      const auto m = decode<cart_session_t>(rb->data, rb->data_size);
      if (!m || m->session_id.empty() || m->start_utime <= 0) {
        ++bad;  // counted and skipped: a malformed announcement names no session
        return;
      }
      got = CartSession{m->cart, m->session_id, m->start_utime, false};
    }
  } l;
  auto* sub = bus.subscribe(channels::kCartSession, &Listener::on, &l);
  const int64_t deadline = nowUtime() + static_cast<int64_t>(timeout_s * 1e6);
  spdlog::info("waiting up to {:.0f} s for the session on {}", timeout_s, channels::kCartSession);
  while (!l.got && !stopRequested() && nowUtime() < deadline) bus.handleTimeout(100);
  bus.unsubscribe(sub);
  if (l.bad > 0) spdlog::warn("{} malformed {} messages skipped", l.bad, channels::kCartSession);
  if (stopRequested()) return std::nullopt;
  if (!l.got) {
    throw InputError("no session announced on " + std::string(channels::kCartSession) + " within " +
                     std::to_string(static_cast<int>(timeout_s)) + " s (is mocart-cart bringing the cart up?)");
  }
  if (!dir.empty()) saveSession(dir, *l.got);
  spdlog::info("joined session {} of cart {}", l.got->session_id, l.got->cart);
  return l.got;
}

}  // namespace mocart
