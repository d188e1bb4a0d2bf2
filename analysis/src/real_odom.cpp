#include "mocart/analysis/real_odom.hpp"

#include "mocart/core/geometry.hpp"

#include <charconv>
#include <cmath>

namespace mocart::tools::real_odom {

namespace cal = mocart::tools::calibrate;

namespace {

double pathLength(const cal::Session& s) {
  double L = 0;
  for (size_t i = 1; i < s.truth.size(); ++i)
    L += std::hypot(s.truth[i].x_m - s.truth[i - 1].x_m, s.truth[i].y_m - s.truth[i - 1].y_m);
  return L;
}

/// x with `decimals` digits after the point (printf's %.Nf).
std::string fixed(double x, int decimals) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::fixed, decimals);
  return std::string(buf, r.ptr);
}

/// The section's figures of one dataset.
struct Figures {
  real_data::Section& sec;
  const std::string& dataset;

  void add(const std::string& metric, const char* method, double v, const std::string& unit, const std::string& note) {
    real_data::Figure f;
    f.dataset = dataset;
    f.metric = metric;
    f.method = method;
    f.value = v;
    // An error's ideal is 0; a fitted parameter has no truth to compare with.
    f.reference = method == std::string("mocart-calibrate") ? kNaN : 0.0;
    f.unit = unit;
    f.note = note;
    sec.figures.push_back(f);
  }

  /// The end errors of odom and gyro with this geometry and gyro calibration against the reference's end.
  void endErrors(const cal::Session& s, double L, const std::string& what, const WheelGeometry& g,
                 const GyroCalibration& c, const std::string& note) {
    const cal::TruthPose& end = s.truth.back();
    const cal::Replay o = cal::replayWheels(s, g), y = cal::replayGyro(s, g, c);
    add("end error, " + what, "odom", 100.0 * std::hypot(o.x_m - end.x_m, o.y_m - end.y_m) / L, "% of path", note);
    add("heading error at the end, " + what, "odom", rad2deg(wrapAngle(o.yaw_rad - end.yaw_rad)), "deg", note);
    add("end error, " + what, "gyro", 100.0 * std::hypot(y.x_m - end.x_m, y.y_m - end.y_m) / L, "% of path", note);
    add("heading error at the end, " + what, "gyro", rad2deg(wrapAngle(y.yaw_rad - end.yaw_rad)), "deg", note);
  }

  /// The fitted parameters against the nominal ones, each with its 1 sigma (or how the totals were used).
  void parameters(const WheelGeometry& nominal, const cal::ReferenceFit& fit) {
    const std::string how = fit.totals ? "whole-run totals (the 0.5 s increments are too noisy here): tick scale from "
                                         "the path length, wheelbase from the net turn, gyro scale from the net turn"
                                       : "fitted to the 0.5 s increments";
    auto sigma = [&](double v) {
      return std::isfinite(v) ? "1 sigma " + std::to_string(100 * v).substr(0, 5) + " %" : how;
    };
    add("tick scale left (fitted / nominal)", "mocart-calibrate",
        fit.geometry.left_diameter_m / nominal.left_diameter_m, "ratio", sigma(fit.sd_left));
    add("tick scale right (fitted / nominal)", "mocart-calibrate",
        fit.geometry.right_diameter_m / nominal.right_diameter_m, "ratio", sigma(fit.sd_right));
    add("wheelbase (fitted / nominal)", "mocart-calibrate", fit.geometry.separation_m / nominal.separation_m, "ratio",
        sigma(fit.sd_separation));
    add("gyro scale factor", "mocart-calibrate", fit.gyro_scale, "ratio", sigma(fit.sd_gyro_scale));
  }
};

}  // namespace

void odometryFigures(real_data::Section& sec, const std::string& dataset, const cal::Session& s,
                     const WheelGeometry& nominal, const cal::ReferenceFit& fit, const Notes& notes) {
  const GyroCalibration nominal_gyro;
  GyroCalibration gyro = nominal_gyro;
  gyro.scale_factor = fit.gyro_scale;
  const double L = pathLength(s);
  Figures figs{sec, dataset};
  const std::string reference = notes.reference + " path " + fixed(L, 3) + " m, net turn " +
                                fixed(rad2deg(s.truth.back().yaw_rad - s.truth.front().yaw_rad), 1) + " deg";
  figs.endErrors(s, L, "nominal", nominal, nominal_gyro, reference + "; " + notes.nominal);
  figs.endErrors(s, L, "calibrated", fit.geometry, gyro, notes.calibrated);
  figs.parameters(nominal, fit);
}

}  // namespace mocart::tools::real_odom
