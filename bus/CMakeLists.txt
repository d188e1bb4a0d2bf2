# The bus every process shares: the one channel table (channels.hpp), the wire-layout check (wire.hpp) and the
# LCM <-> core conversion (convert.hpp), the receiver that reads LCM's datagrams from a socket of its own
# (udpm_receiver.hpp, bus_filter.hpp), sequence numbers (seq.hpp), the clock ping (clock_ping.hpp), STATUS, signals
# and a process's main (process.hpp, cli.hpp), the cart's session (session.hpp) and the simulated session as bus
# messages (sim_events.hpp). It uses the files layer (files/) for the session config and logs.
add_library(mocart_bus STATIC
  src/channels.cpp
  src/convert.cpp
  src/compact_markers.cpp
  src/wire.cpp
  src/seq.cpp
  src/process.cpp
  src/clock_ping.cpp
  src/bus_filter.cpp
  src/udpm_receiver.cpp
  src/session.cpp
  src/sim_events.cpp)
target_include_directories(mocart_bus PUBLIC include)
target_link_libraries(mocart_bus PUBLIC mocart_files mocart_lcmtypes spdlog::spdlog Threads::Threads
                      PRIVATE nlohmann_json::nlohmann_json mocart_warnings)
