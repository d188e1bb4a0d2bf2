#include "mocart/reporting/plots.hpp"

#include "mocart/core/geometry.hpp"
#include "mocart/core/registry.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mocart::eval {

namespace {

const cv::Scalar kBlack(0, 0, 0), kGrey(200, 200, 200);

cv::Scalar colorOf(Method m) {
  const MethodInfo* i = methodInfo(m);
  return i ? cv::Scalar(i->colour.b, i->colour.g, i->colour.r) : kBlack;
}
bool straightOnly(Method m) {
  const MethodInfo* i = methodInfo(m);
  return i && i->straight_paths_only;
}

/// A plot area with data limits, axes, ticks and a legend.
class Chart {
 public:
  Chart(int w, int h, double x0, double x1, double y0, double y1, bool equal_aspect)
      : img_(h, w, CV_8UC3, cv::Scalar(255, 255, 255)) {
    if (x1 - x0 < 1e-9) x1 = x0 + 1;
    if (y1 - y0 < 1e-9) y1 = y0 + 1;
    const double px = 0.05 * (x1 - x0), py = 0.05 * (y1 - y0);
    x0_ = x0 - px, x1_ = x1 + px, y0_ = y0 - py, y1_ = y1 + py;
    if (equal_aspect) {
      const double sx = (x1_ - x0_) / plotW(), sy = (y1_ - y0_) / plotH();
      const double s = std::max(sx, sy);
      const double cx = 0.5 * (x0_ + x1_), cy = 0.5 * (y0_ + y1_);
      x0_ = cx - 0.5 * s * plotW(), x1_ = cx + 0.5 * s * plotW();
      y0_ = cy - 0.5 * s * plotH(), y1_ = cy + 0.5 * s * plotH();
    }
  }
  cv::Point px(double x, double y) const {
    return {kLeft + static_cast<int>((x - x0_) / (x1_ - x0_) * plotW()),
            kTop + static_cast<int>((y1_ - y) / (y1_ - y0_) * plotH())};
  }
  void axes(const std::string& title, const std::string& xlabel, const std::string& ylabel) {
    cv::rectangle(img_, {kLeft, kTop}, {kLeft + plotW(), kTop + plotH()}, kBlack, 1);
    ticks(x0_, x1_, true);
    ticks(y0_, y1_, false);
    text(title, {kLeft, 28}, 0.65, 2);
    text(xlabel, {kLeft + plotW() / 2 - 40, img_.rows - 12}, 0.5, 1);
    text(ylabel, {8, kTop - 10}, 0.5, 1);
  }
  void line(const std::vector<cv::Point2d>& pts, const cv::Scalar& c, int thick = 2) {
    std::vector<cv::Point> p;
    p.reserve(pts.size());
    for (const auto& q : pts) p.push_back(px(q.x, q.y));
    if (p.size() >= 2) cv::polylines(img_, p, false, c, thick, cv::LINE_AA);
  }
  void dot(double x, double y, const cv::Scalar& c, bool filled) {
    cv::circle(img_, px(x, y), 5, c, filled ? -1 : 2, cv::LINE_AA);
  }
  void ellipse(const Ellipse& e, const cv::Scalar& c) {
    std::vector<cv::Point2d> pts;
    for (int i = 0; i <= 72; ++i) {
      const double a = 2 * kPi * i / 72.0;
      const double ex = e.semi_major * std::cos(a), ey = e.semi_minor * std::sin(a);
      pts.push_back({e.center.x() + ex * std::cos(e.angle_rad) - ey * std::sin(e.angle_rad),
                     e.center.y() + ex * std::sin(e.angle_rad) + ey * std::cos(e.angle_rad)});
    }
    line(pts, c, 1);
  }
  void legend(const std::vector<std::pair<std::string, cv::Scalar>>& items) {
    int y = kTop + 18;
    for (const auto& [name, c] : items) {
      cv::line(img_, {kLeft + plotW() - 190, y - 5}, {kLeft + plotW() - 165, y - 5}, c, 3);
      text(name, {kLeft + plotW() - 158, y}, 0.45, 1);
      y += 20;
    }
  }
  void save(const std::string& png) const { cv::imwrite(png, img_); }

 private:
  static constexpr int kLeft = 80, kTop = 50, kRight = 30, kBottom = 60;
  int plotW() const { return img_.cols - kLeft - kRight; }
  int plotH() const { return img_.rows - kTop - kBottom; }
  void text(const std::string& s, cv::Point p, double scale, int thick) {
    cv::putText(img_, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, kBlack, thick, cv::LINE_AA);
  }
  void ticks(double a, double b, bool xaxis) {
    const double span = b - a;
    const double raw = span / 6.0;
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = mag;
    for (double m : {1.0, 2.0, 5.0, 10.0}) {
      if (m * mag >= raw) {
        step = m * mag;
        break;
      }
    }
    for (double v = std::ceil(a / step) * step; v <= b + 1e-12; v += step) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%g", std::abs(v) < 1e-12 ? 0.0 : v);
      if (xaxis) {
        const cv::Point p = px(v, y0_);
        cv::line(img_, {p.x, kTop}, {p.x, kTop + plotH()}, kGrey, 1);
        text(buf, {p.x - 12, kTop + plotH() + 20}, 0.42, 1);
      } else {
        const cv::Point p = px(x0_, v);
        cv::line(img_, {kLeft, p.y}, {kLeft + plotW(), p.y}, kGrey, 1);
        text(buf, {8, p.y + 5}, 0.42, 1);
      }
    }
  }
  cv::Mat img_;
  double x0_, x1_, y0_, y1_;
};

}  // namespace

void plotTrajectory(const SessionData& d, const std::string& png, const std::string& title) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  auto grow = [&](double x, double y) {
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  };
  for (const auto& t : d.truth) grow(t.x_m, t.y_m);
  for (const auto& [m, ps] : d.poses) {
    if (straightOnly(m)) continue;
    for (const auto& p : ps) grow(p.x_m, p.y_m);
  }
  if (x0 > x1) return;
  Chart c(1000, 700, x0, x1, y0, y1, true);
  c.axes(title, "x (m)", "y (m)");
  std::vector<std::pair<std::string, cv::Scalar>> legend;
  std::vector<cv::Point2d> tp;
  for (const auto& t : d.truth) tp.push_back({t.x_m, t.y_m});
  if (!tp.empty()) {
    c.line(tp, kBlack, 3);
    legend.push_back({"ground truth", kBlack});
    c.dot(tp.front().x, tp.front().y, kBlack, true);
  }
  const bool straight = d.path_kind == "straight";
  for (const auto& [m, ps] : d.poses) {
    if (!straight && straightOnly(m)) continue;
    std::vector<cv::Point2d> p;
    for (const auto& q : ps) p.push_back({q.x_m, q.y_m});
    c.line(p, colorOf(m), 2);
    if (!p.empty()) c.dot(p.back().x, p.back().y, colorOf(m), false);
    legend.push_back({methodName(m), colorOf(m)});
  }
  c.legend(legend);
  c.save(png);
}

void plotDistanceError(const SessionData& d, const std::string& png, const std::string& title) {
  if (d.truth.empty()) return;
  const int64_t t0 = d.truth.front().time_us;
  // Truth distance at any instant by interpolation.
  auto truthAt = [&](int64_t t) {
    auto it = std::lower_bound(d.truth.begin(), d.truth.end(), t,
                               [](const TruthPoint& a, int64_t v) { return a.time_us < v; });
    if (it == d.truth.end()) return d.truth.back().distance_m;
    if (it == d.truth.begin()) return it->distance_m;
    const auto& b = *it;
    const auto& a = *(it - 1);
    const double u = static_cast<double>(t - a.time_us) / static_cast<double>(b.time_us - a.time_us);
    return a.distance_m + u * (b.distance_m - a.distance_m);
  };
  double y0 = 0, y1 = 0, x1 = 1;
  std::map<Method, std::vector<cv::Point2d>> series;
  for (const auto& [m, ps] : d.poses) {
    for (size_t i = 0; i < ps.size(); i += 5) {
      const double t = static_cast<double>(ps[i].time_us - t0) * 1e-6;
      const double e = ps[i].distance_m - truthAt(ps[i].time_us);
      series[m].push_back({t, e});
      y0 = std::min(y0, e), y1 = std::max(y1, e), x1 = std::max(x1, t);
    }
  }
  Chart c(1000, 600, 0, x1, y0, y1, false);
  c.axes(title, "time (s)", "distance error (m)");
  std::vector<std::pair<std::string, cv::Scalar>> legend;
  for (const auto& [m, s] : series) {
    c.line(s, colorOf(m), 2);
    legend.push_back({methodName(m), colorOf(m)});
  }
  c.legend(legend);
  c.save(png);
}

void plotReturnErrors(const std::vector<SessionResult>& results, const std::string& png) {
  std::vector<GroupStats> groups = aggregate(results);
  double lim = 0.1;
  for (const auto& r : results) {
    for (const auto& m : r.methods) {
      if (m.end_err_m.allFinite()) lim = std::max({lim, std::abs(m.end_err_m.x()), std::abs(m.end_err_m.y())});
    }
  }
  for (const auto& g : groups) {
    if (g.group != "closed_cw" && g.group != "closed_ccw") continue;
    for (const auto& [m, pts] : g.end_errors) {
      const Ellipse e = twoSigmaEllipse(pts);
      lim = std::max({lim, std::abs(e.center.x()) + e.semi_major, std::abs(e.center.y()) + e.semi_major});
    }
  }
  Chart c(800, 800, -lim, lim, -lim, lim, true);
  c.axes("Return error (est - truth): filled CW, open CCW, 2-sigma", "x error (m)", "y error (m)");
  for (const auto& r : results) {
    for (const auto& m : r.methods) {
      if (m.end_err_m.allFinite()) c.dot(m.end_err_m.x(), m.end_err_m.y(), colorOf(m.method), r.direction > 0);
    }
  }
  std::vector<std::pair<std::string, cv::Scalar>> legend;
  std::map<Method, bool> seen;
  for (const auto& g : groups) {
    if (g.group != "closed_cw" && g.group != "closed_ccw") continue;
    for (const auto& [m, pts] : g.end_errors) {
      if (pts.size() >= 2) c.ellipse(twoSigmaEllipse(pts), colorOf(m));
      if (!seen[m]) legend.push_back({methodName(m), colorOf(m)});
      seen[m] = true;
    }
  }
  c.legend(legend);
  c.save(png);
}

}  // namespace mocart::eval

namespace mocart::eval {

void plotGaitVsDistance(const std::vector<gait::Stride>& strides, const std::vector<gait::Stride>& truth,
                        double gait::Stride::*member, const std::string& ylabel, const std::string& png,
                        const std::string& title) {
  const cv::Scalar kLeftFoot(200, 80, 30), kRightFoot(40, 40, 210);  // BGR: blue left, red right
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  std::vector<cv::Point2d> left, right, tl, tr;
  auto collect = [&](const std::vector<gait::Stride>& v, std::vector<cv::Point2d>& l, std::vector<cv::Point2d>& r) {
    for (const gait::Stride& s : v) {
      const double y = s.*member;
      if (!std::isfinite(y) || !std::isfinite(s.distance_m)) continue;
      (s.foot == Foot::kLeft ? l : r).push_back({s.distance_m, y});
      x0 = std::min(x0, s.distance_m), x1 = std::max(x1, s.distance_m), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  };
  collect(strides, left, right);
  collect(truth, tl, tr);
  if (x0 > x1) return;
  Chart c(1000, 600, x0, x1, y0, y1, false);
  c.axes(title, "distance walked at the stride's start (m)", ylabel);
  std::vector<std::pair<std::string, cv::Scalar>> legend;
  c.line(left, kLeftFoot, 2);
  c.line(right, kRightFoot, 2);
  for (const auto& p : left) c.dot(p.x, p.y, kLeftFoot, true);
  for (const auto& p : right) c.dot(p.x, p.y, kRightFoot, false);
  legend.push_back({"left", kLeftFoot});
  legend.push_back({"right", kRightFoot});
  if (!tl.empty() || !tr.empty()) {  // on top, thin: where the detected strides depart from it shows
    c.line(tl, kBlack, 1);
    c.line(tr, kBlack, 1);
    legend.push_back({"truth (simulation)", kBlack});
  }
  c.legend(legend);
  c.save(png);
}

void plotSeries(const std::vector<PlotSeries>& series, const std::string& png, const std::string& title,
                const std::string& xlabel, const std::string& ylabel, bool equal_aspect, int width, int height) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& s : series) {
    for (const auto& [x, y] : s.points) {
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  }
  if (x0 > x1) return;
  Chart c(width, height, x0, x1, y0, y1, equal_aspect);
  c.axes(title, xlabel, ylabel);
  std::vector<std::pair<std::string, cv::Scalar>> legend;
  for (const auto& s : series) {
    const cv::Scalar col(s.colour.b, s.colour.g, s.colour.r);
    std::vector<cv::Point2d> p;
    for (const auto& [x, y] : s.points) p.push_back({x, y});
    c.line(p, col, s.thickness);
    legend.push_back({s.name, col});
  }
  c.legend(legend);
  c.save(png);
}

}  // namespace mocart::eval

namespace mocart::eval {

void plotSpectra(const std::vector<std::pair<std::string, const signal::Spectrum*>>& curves, double cutoff_hz,
                 const std::string& png, const std::string& title) {
  const cv::Scalar palette[] = {{40, 40, 210}, {200, 80, 30}, {30, 150, 30}, {160, 60, 160}};  // BGR
  double x1 = 0, y0 = 1e300, y1 = -1e300;
  std::vector<std::vector<cv::Point2d>> lines;
  for (const auto& [name, s] : curves) {
    std::vector<cv::Point2d> pts;
    for (size_t k = 1; k < s->f_hz.size() && k < s->density.size(); ++k) {  // bin 0: the removed mean
      const double d = s->density[k] * 1e6;                                 // mm^2/Hz
      if (!(d > 0) || !std::isfinite(d)) continue;
      const double y = std::log10(d);
      pts.push_back({s->f_hz[k], y});
      x1 = std::max(x1, s->f_hz[k]), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
    lines.push_back(std::move(pts));
  }
  if (y0 > y1) return;
  Chart c(1000, 600, 0.0, x1, y0, y1, false);
  c.axes(title, "frequency (Hz)", "log10 PSD (mm^2/Hz)");
  std::vector<std::pair<std::string, cv::Scalar>> legend;
  for (size_t i = 0; i < lines.size(); ++i) {
    const cv::Scalar col = palette[i % 4];
    c.line(lines[i], col, 2);
    legend.push_back({curves[i].first, col});
  }
  c.line({{cutoff_hz, y0}, {cutoff_hz, y1}}, kBlack, 1);
  char b[64];
  std::snprintf(b, sizeof b, "high-pass cut-off %g Hz", cutoff_hz);
  legend.push_back({b, kBlack});
  c.legend(legend);
  c.save(png);
}

}  // namespace mocart::eval
