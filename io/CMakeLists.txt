# The I/O layer's formats: a session log read into memory (session_log), the exports (C3D, TRC, TUM, CSV), the
# marker files of mocap systems (TRC, C3D through ezc3d: marker_files, marker_file_io), the C3D processor-type
# converter (c3d_processor), C3D files of every processor type (c3d), the command line's regexes and the importers of
# logs recorded outside mocart (mocart-import: foreign LCM logs, ROS 1 bags, marker files). Log I/O and the config
# are in files/, the bus in bus/.
add_library(mocart_io STATIC src/session_log.cpp src/session_reader.cpp src/stream_chain.cpp src/export.cpp src/c3d.cpp src/regex.cpp
            src/marker_files.cpp src/marker_file_io.cpp src/c3d_processor.cpp src/import.cpp src/import_bag.cpp src/import_markers.cpp
            src/import_file.cpp)
target_include_directories(mocart_io PUBLIC include)
# Two unity objects: the session log's reading apart from the file formats (ezc3d's C3D, the importers), so that a
# tool that reads no C3D file does not load ezc3d (tools/CMakeLists.txt).
set_target_properties(mocart_io PROPERTIES UNITY_BUILD_MODE GROUP)
get_target_property(_io_sources mocart_io SOURCES)
foreach(_f ${_io_sources})
  if(NOT _f MATCHES "(session_log|session_reader|stream_chain|regex)\\.cpp$")
    set_source_files_properties(${_f} PROPERTIES UNITY_GROUP io_ezc3d)
  else()
    set_source_files_properties(${_f} PROPERTIES UNITY_GROUP io)
  endif()
endforeach()
target_link_libraries(mocart_io PUBLIC mocart_bus mocart_analysis PRIVATE mocart_ezc3d mocart_warnings)

# The pure parts among them (bytes or text in, frames or bytes out: the TRC parser and the C3D converter; numbers
# in, verdicts out: the consistent chain of a numbered stream, stream_chain) use only the standard library, Eigen
# and core's header-only helpers, checked like core/ (no LCM, logging, files, clocks or OS).
set(_pure include/mocart/io/marker_files.hpp src/marker_files.cpp include/mocart/io/c3d_processor.hpp
    src/c3d_processor.cpp include/mocart/io/stream_chain.hpp src/stream_chain.cpp)
set(_files "")
foreach(_f ${_pure})
  list(APPEND _files ${CMAKE_CURRENT_SOURCE_DIR}/${_f})
endforeach()
string(REPLACE ";" "," _files "${_files}")
add_custom_target(mocart_io_parsers_seam ALL
  COMMAND ${CMAKE_COMMAND} -DSEAM_NAME=mocart_io_parsers -DSEAM_FILES=${_files} -P ${CMAKE_SOURCE_DIR}/cmake/CheckCoreSeam.cmake
  COMMENT "Checking that io's TRC parser, C3D converter and stream chain use only the standard library")
add_dependencies(mocart_io mocart_io_parsers_seam)
