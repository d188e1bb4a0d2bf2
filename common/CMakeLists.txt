# Process support shared by drivers, the estimator and tools: the LCM conversion layer, channel names, session
# configuration, event-log reading/writing, STATUS, signals. Everything that touches the bus or files; core does not.
add_library(mocart_common STATIC
  src/channels.cpp
  src/convert.cpp
  src/wire.cpp
  src/config.cpp
  src/config_table.cpp
  src/logio.cpp
  src/seq.cpp
  src/process.cpp
  src/clock_ping.cpp
  src/bus_filter.cpp
  src/udpm_receiver.cpp
  src/session.cpp
  src/sim_events.cpp
  src/progress.cpp)
target_include_directories(mocart_common PUBLIC include)
target_link_libraries(mocart_common PUBLIC mocart_core mocart_sim mocart_lcmtypes spdlog::spdlog yaml-cpp Threads::Threads
                      PRIVATE nlohmann_json::nlohmann_json mocart_warnings)
