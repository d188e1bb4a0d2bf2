# The report: plots (OpenCV: mocart-eval's and mocart-calibrate's Allan deviation), the markdown sections and
# summary.json of mocart-eval, and the figure index. It takes what the analysis computed; it reads no log.
add_library(mocart_reporting STATIC src/plots.cpp src/report.cpp src/real_data_report.cpp src/closed_path_report.cpp
            src/vibration_report.cpp src/report_figures.cpp src/calibration_plot.cpp)
target_include_directories(mocart_reporting PUBLIC include)
target_link_libraries(mocart_reporting PUBLIC mocart_analysis mocart_bus nlohmann_json::nlohmann_json
                      PRIVATE mocart_opencv mocart_warnings)
