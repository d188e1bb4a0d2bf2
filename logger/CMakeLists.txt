# mocart-record: the recorder library (logic, unit-tested) and its thin main. logger/mocart-record is the
# command users and scripts call: it execs build/bin/mocart-record. See logger/README.md.
find_package(CLI11 CONFIG REQUIRED)
execute_process(COMMAND git -C ${CMAKE_SOURCE_DIR} describe --always --dirty OUTPUT_VARIABLE _rev
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT _rev)
  set(_rev unknown)
endif()
add_library(mocart_recorder STATIC src/recorder.cpp)
target_include_directories(mocart_recorder PUBLIC include)
target_link_libraries(mocart_recorder PUBLIC mocart_bus PRIVATE nlohmann_json::nlohmann_json mocart_warnings)
target_compile_definitions(mocart_recorder PRIVATE MOCART_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           MOCART_BUILD_REVISION="${_rev}" MOCART_VERSION="${PROJECT_VERSION}")
add_executable(mocart-record src/main.cpp)
target_link_libraries(mocart-record PRIVATE mocart_recorder CLI11::CLI11 mocart_warnings)

mocart_thin_mains()  # the mains of this folder (top CMakeLists.txt)
