# Every binary that ctest label "unit" runs (scripts/run_sanitized_unit_tests.sh builds only these).
add_custom_target(mocart_unit)
add_subdirectory(unit)
add_subdirectory(integration)
add_subdirectory(fuzz)
add_subdirectory(golden)
