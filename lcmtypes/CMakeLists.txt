# Bindings are generated into the build tree from every mocart/*.lcm (a new type is picked up without editing this
# file); nothing generated is committed.
file(GLOB MOCART_LCM_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/mocart/*.lcm")
list(SORT MOCART_LCM_FILES)

lcm_wrap_types(
  CPP_HEADERS mocart_cpp_headers
  PYTHON_SOURCES mocart_py_sources
  JAVA_SOURCES mocart_java_sources
  DESTINATION ${CMAKE_CURRENT_BINARY_DIR}/gen
  ${MOCART_LCM_FILES})

add_custom_target(mocart_lcmtypes_gen ALL DEPENDS ${mocart_cpp_headers} ${mocart_py_sources})
add_library(mocart_lcmtypes INTERFACE)
add_dependencies(mocart_lcmtypes mocart_lcmtypes_gen)
target_include_directories(mocart_lcmtypes SYSTEM INTERFACE ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(mocart_lcmtypes INTERFACE lcm)

# Python package folder: PYTHONPATH=build/lcmtypes/gen lets a script `import mocart`.
set(MOCART_PYTHONPATH ${CMAKE_CURRENT_BINARY_DIR}/gen CACHE INTERNAL "")

if(Java_FOUND)
  include(UseJava)
  add_jar(mocart_lcmtypes_jar SOURCES ${mocart_java_sources} INCLUDE_JARS ${MOCART_LCM_JAR}
          OUTPUT_NAME mocart_lcmtypes)
  set(MOCART_JAR ${CMAKE_CURRENT_BINARY_DIR}/mocart_lcmtypes.jar CACHE INTERNAL "")
else()
  message(WARNING "No Java compiler: the lcm-spy type jar is not built")
endif()
