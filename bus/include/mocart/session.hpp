// Joining the session a cart runs (docs/cart.md): the launcher (mocart-cart) announces it on CART_SESSION; a
// process started with `--session bus` waits for that announcement at its first start and keeps it in
// $MOCART_STATE_DIR/session, so that, restarted by its supervisor after a crash, it rejoins the same session at once
// and without the launcher. The launcher clears the state folder before each new session.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <optional>
#include <string>

namespace mocart {

struct CartSession {
  std::string cart;
  std::string session_id;
  int64_t start_utime = 0;  ///< wall clock, us since epoch
  bool rejoined = false;    ///< read back from the state folder (this process had joined it before: a restart)
};

/// $MOCART_STATE_DIR, "" if unset.
std::string stateDir();

/// The session kept in the state folder, nullopt if there is none (or no state folder). Throws InputError if the
/// file is there but unreadable or malformed (it names the file and what is wrong).
std::optional<CartSession> readSavedSession(const std::string& state_dir);
/// Writes it atomically (temporary file, then rename). Throws InputError if it cannot.
void saveSession(const std::string& state_dir, const CartSession& s);
/// The file's text and its parse: "cart=...\nsession_id=...\nstart_utime=...\n".
std::string formatSession(const CartSession& s);
std::optional<CartSession> parseSession(const std::string& text);

/// The session to join: the one kept in $MOCART_STATE_DIR if there is one (rejoined = true), else the next
/// CART_SESSION announcement on the bus, waited for at most timeout_s (then InputError), and kept in the state
/// folder when there is one. Returns nullopt only if a stop was requested while waiting.
std::optional<CartSession> joinSession(lcm::LCM& bus, double timeout_s);

}  // namespace mocart
