# The seam check: fails if a file includes LCM, spdlog, OpenCV, fmt, yaml, file or stream I/O, clocks, threads,
# random devices or an OS API. Checked: every .hpp/.cpp/.h below CORE_DIR (core/), or the files in SEAM_FILES
# (';'-separated; a parser library's sources and the headers it uses), named SEAM_NAME in the message.
if(DEFINED CORE_DIR)
  file(GLOB_RECURSE _files "${CORE_DIR}/*.hpp" "${CORE_DIR}/*.cpp" "${CORE_DIR}/*.h")
  file(RELATIVE_PATH _name "${CMAKE_CURRENT_LIST_DIR}/.." "${CORE_DIR}")
  set(_name "${_name}/")
else()
  string(REPLACE "," ";" _files "${SEAM_FILES}")
  set(_name "${SEAM_NAME}")
endif()
if(NOT _files)
  message(FATAL_ERROR "seam check of ${_name}: no files given")
endif()
set(_forbidden
  "lcm/" "lcm\\.h" "spdlog" "opencv" "fmt/" "yaml-cpp" "CLI/" "ezc3d" "mocart/[a-z_]+_t\\.hpp"
  # files and streams
  "fstream" "iostream" "istream" "ostream" "sstream" "cstdio" "stdio\\.h" "filesystem"
  # clocks, threads, randomness
  "chrono" "ctime" "time\\.h" "thread" "mutex" "shared_mutex" "condition_variable" "future" "atomic" "random"
  "csignal" "signal\\.h" "pthread\\.h"
  # the operating system
  "unistd\\.h" "fcntl\\.h" "termios\\.h" "poll\\.h" "pty\\.h" "netdb\\.h" "sys/" "linux/" "arpa/" "netinet/" "dlfcn\\.h")
string(REPLACE ";" "|" _re "${_forbidden}")
set(_bad "")
foreach(_f ${_files})
  if(NOT EXISTS "${_f}")
    message(FATAL_ERROR "seam check of ${_name}: ${_f} does not exist")
  endif()
  file(STRINGS "${_f}" _lines REGEX "^[ \t]*#[ \t]*include")
  foreach(_l ${_lines})
    if(_l MATCHES "[<\"](${_re})")
      list(APPEND _bad "${_f}: ${_l}")
    endif()
  endforeach()
endforeach()
if(_bad)
  string(REPLACE ";" "\n  " _msg "${_bad}")
  message(FATAL_ERROR
          "${_name} must use only Eigen and the standard library (no bus, logging, files, clocks or OS):\n  ${_msg}")
endif()
