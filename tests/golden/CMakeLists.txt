# The golden regression: fixed simulated sessions through the estimator, compared exactly with the committed
# fingerprint and values (tools/src/golden/golden.hpp). A deliberate change of numbers: build/bin/mocart-golden --write
# tests/golden/fingerprint.txt --values tests/golden/values.csv, and say in the commit why every changed line changed
# (the values file's diff says by how much).
add_test(NAME regression.golden COMMAND mocart-golden --check ${CMAKE_CURRENT_SOURCE_DIR}/fingerprint.txt
                                          --values ${CMAKE_CURRENT_SOURCE_DIR}/values.csv)
set_tests_properties(regression.golden PROPERTIES LABELS regression TIMEOUT 600)
# The style: every C++ file as .clang-format formats it.
find_program(MOCART_CLANG_FORMAT clang-format-14)
if(MOCART_CLANG_FORMAT)
  add_test(NAME regression.format COMMAND bash -c "cd '${CMAKE_SOURCE_DIR}' && git ls-files -z '*.cpp' '*.hpp' | grep -zv '^tests/fuzz/corpus' | xargs -0 '${MOCART_CLANG_FORMAT}' --dry-run -Werror"
           )
  set_tests_properties(regression.format PROPERTIES LABELS regression)
endif()
# No function outside tests grows past 80 lines: the ones still over are listed in tests/long_functions.txt, which
# may only shrink (scripts/long_functions.py).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME regression.long_functions
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/scripts/long_functions.py --root ${CMAKE_SOURCE_DIR}
                   --check ${CMAKE_SOURCE_DIR}/tests/long_functions.txt)
  set_tests_properties(regression.long_functions PROPERTIES LABELS regression)
endif()
