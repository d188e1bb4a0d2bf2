# The I/O layer's formats: a session log read into memory (session_log), the exports (C3D, TRC, TUM, CSV), C3D
# files of every processor type and the command line's regexes. Log I/O, config and the bus are in common/ for now.
add_library(mocart_io STATIC src/session_log.cpp src/export.cpp src/c3d.cpp src/regex.cpp)
target_include_directories(mocart_io PUBLIC include)
target_link_libraries(mocart_io PUBLIC mocart_common mocart_analysis PRIVATE mocart_mocap_protocols mocart_warnings)
