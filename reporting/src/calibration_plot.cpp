#include "mocart/reporting/calibration_plot.hpp"

#include "mocart/reporting/format.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

namespace mocart::tools::calibrate {

namespace {

std::string fmt(const char* f, double v) { return reporting::formatted(f, v); }

}  // namespace

void allanPlot(const AllanFit& f, const std::string& png_path) {
  if (f.points.empty()) throw std::runtime_error("no Allan deviation points to plot");
  const int W = 820, H = 600, L = 90, R = 30, T = 40, B = 70;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double lx0 = std::floor(std::log10(f.points.front().tau_s)), lx1 = std::ceil(std::log10(f.points.back().tau_s));
  double ly0 = 1e9, ly1 = -1e9;
  for (const auto& p : f.points) ly0 = std::min(ly0, std::log10(p.adev)), ly1 = std::max(ly1, std::log10(p.adev));
  ly0 = std::floor(ly0 - 0.2);
  ly1 = std::ceil(ly1 + 0.2);
  if (lx1 <= lx0) lx1 = lx0 + 1;
  auto px = [&](double tau, double s) {
    return cv::Point(L + static_cast<int>((std::log10(tau) - lx0) / (lx1 - lx0) * (W - L - R)),
                     T + static_cast<int>((ly1 - std::log10(s)) / (ly1 - ly0) * (H - T - B)));
  };
  const cv::Scalar black(0, 0, 0), grey(210, 210, 210), blue(200, 80, 0), red(0, 0, 220), green(0, 150, 0);
  for (double d = lx0; d <= lx1 + 1e-9; d += 1) {
    cv::line(img, px(std::pow(10, d), std::pow(10, ly0)), px(std::pow(10, d), std::pow(10, ly1)), grey, 1);
    cv::putText(img, "1e" + std::to_string(static_cast<int>(d)),
                px(std::pow(10, d), std::pow(10, ly0)) + cv::Point(-15, 20), cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1,
                cv::LINE_AA);
  }
  for (double d = ly0; d <= ly1 + 1e-9; d += 1) {
    cv::line(img, px(std::pow(10, lx0), std::pow(10, d)), px(std::pow(10, lx1), std::pow(10, d)), grey, 1);
    cv::putText(img, "1e" + std::to_string(static_cast<int>(d)),
                px(std::pow(10, lx0), std::pow(10, d)) + cv::Point(-45, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1,
                cv::LINE_AA);
  }
  cv::rectangle(img, {L, T}, {W - R, H - B}, black, 1);
  auto curve = [&](auto fn, const cv::Scalar& c) {
    std::vector<cv::Point> pts;
    for (int i = 0; i <= 100; ++i) {
      const double lt = lx0 + (lx1 - lx0) * i / 100.0;
      const double v = fn(std::pow(10, lt));
      if (v > 0 && std::log10(v) >= ly0 && std::log10(v) <= ly1) pts.push_back(px(std::pow(10, lt), v));
    }
    if (pts.size() >= 2) cv::polylines(img, pts, false, c, 1, cv::LINE_AA);
  };
  if (f.arw_rad_per_sqrt_s > 0) curve([&](double t) { return f.arw_rad_per_sqrt_s / std::sqrt(t); }, blue);
  if (f.rrw_radps_per_sqrt_s > 0) curve([&](double t) { return f.rrw_radps_per_sqrt_s * std::sqrt(t / 3.0); }, red);
  curve([&](double) { return 0.664 * f.bias_instability_radps; }, green);
  std::vector<cv::Point> pts;
  for (const auto& p : f.points) pts.push_back(px(p.tau_s, p.adev));
  cv::polylines(img, pts, false, black, 2, cv::LINE_AA);
  for (const auto& p : pts) cv::circle(img, p, 3, black, -1, cv::LINE_AA);
  auto label = [&](const std::string& t, int row, const cv::Scalar& c) {
    cv::putText(img, t, {L + 10, T + 20 + 18 * row}, cv::FONT_HERSHEY_SIMPLEX, 0.45, c, 1, cv::LINE_AA);
  };
  label("gyro Allan deviation (overlapping), rad/s vs tau, s; " + fmt("%.0f", f.duration_s) + " s still", 0, black);
  label("ARW N = " + fmt("%.3g", f.arw_rad_per_sqrt_s) + " rad/sqrt(s) (-1/2 line at 1 s)", 1, blue);
  label("bias instability B = " + fmt("%.3g", f.bias_instability_radps) + " rad/s (min / 0.664 at " +
            fmt("%.3g", f.tau_min_s) + " s)",
        2, green);
  label("RRW K = " + fmt("%.3g", f.rrw_radps_per_sqrt_s) + " rad/s/sqrt(s) (+1/2 line at 3 s)", 3, red);
  cv::putText(img, "tau, s", {W / 2 - 20, H - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  if (!cv::imwrite(png_path, img)) throw std::runtime_error("cannot write " + png_path);
}

}  // namespace mocart::tools::calibrate
