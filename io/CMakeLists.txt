# The I/O layer's formats: a session log read into memory (session_log), the exports (C3D, TRC, TUM, CSV), C3D
# files of every processor type, the command line's regexes and the importers of logs recorded outside mocart
# (mocart-import: foreign LCM logs, ROS 1 bags, marker files read through the mocap drivers' readers). Log I/O,
# config and the bus are in common/ for now.
add_library(mocart_io STATIC src/session_log.cpp src/export.cpp src/c3d.cpp src/regex.cpp src/import.cpp
            src/import_bag.cpp src/import_markers.cpp src/import_file.cpp)
target_include_directories(mocart_io PUBLIC include)
target_link_libraries(mocart_io PUBLIC mocart_common mocart_analysis PRIVATE mocart_mocap_protocols mocart_warnings)
