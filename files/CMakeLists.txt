# The files every process reads and writes: the session configuration (config.hpp, one table of parameters:
# config_table.hpp), LCM event logs (logio.hpp), progress lines (progress.hpp), and the exit codes and input error
# every program shares (errors.hpp), and the logs' chunks (log_chunk.hpp, the one message type it encodes itself).
# No bus: tools that only read files link this alone. The loader's warnings (a moved key) go to spdlog's default
# logger, as every process's do.
add_library(mocart_files STATIC src/config.cpp src/config_table.cpp src/log_chunk.cpp src/logio.cpp
                                src/progress.cpp)
target_include_directories(mocart_files PUBLIC include)
target_link_libraries(mocart_files PUBLIC mocart_core mocart_sim yaml-cpp Threads::Threads
                      PRIVATE spdlog::spdlog mocart_warnings mocart_lcmtypes mocart_lz4 ZLIB::ZLIB)
