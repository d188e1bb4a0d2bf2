#include "mocart/tools/real_foot.hpp"

#include "mocart/io/marker_files.hpp"

#include <cstdlib>
#include <filesystem>

#include <unistd.h>

namespace mocart::tools::real_foot {

namespace fs = std::filesystem;

MarkerFrames framesOf(const drivers::MarkerFile& f) { return {f.labels, f.times_s, f.frames_m}; }

std::vector<StoredEvent> eventsOf(const drivers::MarkerFile& f) {
  std::vector<StoredEvent> out;
  out.reserve(f.events.size());
  for (const drivers::MarkerEvent& e : f.events) out.push_back({e.context, e.label, e.time_s});
  return out;
}

FootRun runFoot(const drivers::MarkerFile& f, const Eigen::Matrix3d& to_cart, const FootConfig& c) {
  return runFoot(framesOf(f), to_cart, c);
}

FootConfig footConfigFor(const drivers::MarkerFile& f, const Eigen::Matrix3d& to_cart,
                         const std::vector<std::string>& left, const std::vector<std::string>& right, double margin_m) {
  return footConfigFor(framesOf(f), to_cart, left, right, margin_m);
}

Eigen::Matrix3d alignWalkWithX(const drivers::MarkerFile& f, const Eigen::Matrix3d& up_to_z,
                               const std::vector<std::string>& foot_labels) {
  return alignWalkWithX(framesOf(f), up_to_z, foot_labels);
}

namespace {

/// The C3D walks' stance height: the lowest foot marker in the file plus this (a standing trial's figure). The
/// overground walks' toe markers clear the floor by only 2-3 cm in swing (walk.c3d), so the margin is small.
constexpr double kC3dStanceMarginM = 0.015;
/// The treadmill TRC's: its heel and toe markers stand 3-7 cm high; 5 cm above the lowest.
constexpr double kTrcStanceMarginM = 0.05;

struct TreadmillFile {
  std::string path;
  std::vector<std::string> left, right;
  double margin_m, belt_mps;
  std::string belt_note;
};

/// Treadmill walking and running (the TRCs are reference only: read from the data folder, never copied).
const std::vector<TreadmillFile>& treadmillFiles() {
  static const std::vector<TreadmillFile> files{
      {"trc/subject01_walk1_treadmill_walk.trc",
       {"L.Heel", "L.Midfoot.Sup", "L.Midfoot.Lat", "L.Toe.Tip"},
       {"R.Heel", "R.Midfoot.Sup", "R.Midfoot.Lat", "R.Toe.Tip"},
       kTrcStanceMarginM,
       kTreadmillBeltMps,
       "belt speed measured independently from the stance feet (MANIFEST.md)"},
      {"trc/rajagopal_run_treadmill.trc",
       {"LCAL", "LTOE", "LMT5"},
       {"RCAL", "RTOE", "RMT5"},
       kTrcStanceMarginM,
       kRunningBeltMps,
       "running with flight phases; belt about 3.8 m/s from the stance feet, good to about 2 % (MANIFEST.md)"},
      {"c3d/fukuchi_RBDS001_run_treadmill_3p5.c3d",
       {"L.Heel.Bottom", "L.Heel.Lateral", "L.Heel.Top", "L.MT1", "L.MT5"},
       {"R.Heel.Bottom", "R.Heel.Lateral", "R.Heel.Top", "R.MT1", "R.MT5"},
       kC3dStanceMarginM,
       kHeldOutRunningBeltMps,
       "running at 150 Hz; the belt's nominal 3.5 m/s (RBDS T35), a held-out check nothing was fitted to"},
  };
  return files;
}

void treadmill(real_data::Section& sec, const std::string& data_dir, const TreadmillFile& t) {
  const fs::path path = fs::path(data_dir) / t.path;
  if (!fs::exists(path)) {
    sec.skipped.push_back(t.path + ": absent from " + data_dir);
    return;
  }
  try {
    const bool trc = path.extension() == ".trc";
    const drivers::MarkerFile f = trc ? drivers::readTrc(path.string()) : drivers::readC3d(path.string());
    treadmillFigures(sec, t.path, framesOf(f), t.left, t.right, t.margin_m, t.belt_mps, t.belt_note);
  } catch (const std::exception& e) {
    sec.skipped.push_back(t.path + ": unreadable (" + e.what() + ")");
  }
}

/// An overground walk (C3D) read from path, shown in the section as dataset.
void stillCart(real_data::Section& sec, const std::string& dataset, const fs::path& path,
               const std::vector<std::string>& left, const std::vector<std::string>& right) {
  try {
    const drivers::MarkerFile f = drivers::readC3d(path.string());
    stillCartFigures(sec, dataset, framesOf(f), eventsOf(f), left, right, kC3dStanceMarginM);
  } catch (const std::exception& e) {
    sec.skipped.push_back(dataset + ": unreadable (" + e.what() + ")");
  }
}

/// The walk of walk.c3d.zip, unzipped into a temporary folder.
void zippedWalk(real_data::Section& sec, const std::string& data_dir, const std::string& walk) {
  const fs::path tmp = fs::temp_directory_path() / ("mocart_walk_c3d_" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  const std::string cmd =
      "unzip -o -q '" + (fs::path(data_dir) / walk).string() + "' walk.c3d -d '" + tmp.string() + "' > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0 || !fs::exists(tmp / "walk.c3d")) {
    sec.skipped.push_back(walk + ": could not unzip (needs the unzip program)");
  } else {
    stillCart(sec, walk, tmp / "walk.c3d", {"LHEE", "LTOE"}, {"RHEE", "RTOE"});
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
}

}  // namespace

real_data::Section footOnRealFeet(const std::string& data_dir) {
  real_data::Section sec;
  sec.title = "Foot-referenced method on real feet";
  for (const TreadmillFile& t : treadmillFiles()) treadmill(sec, data_dir, t);
  // Overground walks (C3D, MIT and Apache-2.0).
  const std::string qualisys = "c3d/Qualisys.c3d";
  if (!fs::exists(fs::path(data_dir) / qualisys)) {
    sec.skipped.push_back(qualisys + ": absent from " + data_dir);
  } else {
    stillCart(sec, qualisys, fs::path(data_dir) / qualisys, {"L_FCC", "L_FM1", "L_FM5"}, {"R_FCC", "R_FM1", "R_FM5"});
  }
  const std::string walk = "c3d/walk.c3d.zip";
  if (!fs::exists(fs::path(data_dir) / walk)) {
    sec.skipped.push_back(walk + ": absent from " + data_dir);
  } else {
    zippedWalk(sec, data_dir, walk);
  }
  return sec;
}

}  // namespace mocart::tools::real_foot
