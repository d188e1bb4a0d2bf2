# The analysis math: the paper's error metrics (Eq. 6-8) and the evaluation of a session against its reference,
# gait events, signal processing, the vibration measurement, the calibration's fits and the real-data figures, used
# by the evaluation, the calibration and the reports. Pure like core: Eigen and the standard library only, checked by the build.
add_library(mocart_analysis STATIC src/metrics.cpp src/gait.cpp src/signal.cpp src/evaluation.cpp
            src/vibration_measurement.cpp src/calibration.cpp
            src/real_foot.cpp src/real_odom.cpp)
target_include_directories(mocart_analysis PUBLIC include)
target_link_libraries(mocart_analysis PUBLIC mocart_core PRIVATE mocart_warnings)
set_target_properties(mocart_analysis PROPERTIES POSITION_INDEPENDENT_CODE ON)
mocart_seam_check(mocart_analysis ${CMAKE_CURRENT_SOURCE_DIR})
