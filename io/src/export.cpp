#include "mocart/io/export.hpp"

#include "mocart/analysis/gait.hpp"
#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/process.hpp"

#include <ezc3d/ezc3d_all.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

namespace mocart::tools::exporter {

namespace fs = std::filesystem;

namespace {

constexpr double kMmPerM = 1000.0;
/// A measured rate within this fraction of a whole number of Hz is that number (mocap systems run at whole rates;
/// the frame times are whole microseconds, so 100 Hz over 25 s measures 100.0000x).
constexpr double kRateSnap = 1e-3;
/// At most this many frame numbers per frame in the log (the rest lost) before the numbering is not believed.
constexpr size_t kMaxRowsPerFrame = 10;

struct File {
  explicit File(const std::string& path) : path_(path), f_(std::fopen(path.c_str(), "wb")) {
    if (!f_) throw std::runtime_error("cannot create " + path);
  }
  ~File() {
    if (f_) std::fclose(f_);
  }
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  FILE* get() const { return f_; }
  void close() {
    const bool bad = std::ferror(f_) != 0;
    const int rc = std::fclose(f_);
    f_ = nullptr;
    if (bad || rc != 0) throw std::runtime_error("cannot write " + path_);
  }

 private:
  std::string path_;
  FILE* f_;
};

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, sep)) out.push_back(cur);
  return out;
}

std::string join(const std::vector<std::string>& v) {
  std::string o;
  for (const std::string& s : v) o += (o.empty() ? "" : ", ") + s;
  return o;
}

double sdOf(double var) { return std::isfinite(var) && var >= 0 ? std::sqrt(var) : kNaN; }

bool wants(const Options& o, Format f) { return std::find(o.formats.begin(), o.formats.end(), f) != o.formats.end(); }

}  // namespace

std::vector<Format> parseFormats(const std::string& list) {
  std::vector<Format> out;
  for (const std::string& raw : split(list, ',')) {
    std::string w = raw;
    w.erase(std::remove(w.begin(), w.end(), ' '), w.end());
    Format f;
    if (w == "c3d") {
      f = Format::kC3d;
    } else if (w == "trc") {
      f = Format::kTrc;
    } else if (w == "csv") {
      f = Format::kCsv;
    } else if (w == "tum") {
      f = Format::kTum;
    } else {
      throw ConfigError("command line", "--formats", "'" + raw + "' is not a format (c3d, trc, csv, tum)");
    }
    if (std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
  }
  if (out.empty()) throw ConfigError("command line", "--formats", "no format given (c3d, trc, csv, tum)");
  return out;
}

MarkerSource parseMarkerSource(const std::string& s) {
  if (s == "auto") return MarkerSource::kAuto;
  if (s == "smoothed") return MarkerSource::kSmoothed;
  if (s == "live") return MarkerSource::kLive;
  throw ConfigError("command line", "--markers", "'" + s + "' is not smoothed, live or auto");
}

Up parseUp(const std::string& s) {
  if (s == "z") return Up::kZ;
  if (s == "y") return Up::kY;
  throw ConfigError("command line", "--up", "'" + s + "' is not z or y");
}

MarkerTable buildTable(const std::vector<WorldMarkers>& frames, const std::string& channel) {
  MarkerTable t;
  t.channel = channel;
  // Frames in log order whose numbers increase; any other is counted and skipped.
  std::vector<const WorldMarkers*> keep;
  for (const WorldMarkers& f : frames) {
    if (!keep.empty() && f.frame_number <= keep.back()->frame_number) {
      ++t.out_of_order;
      continue;
    }
    keep.push_back(&f);
  }
  if (keep.size() < 2) {
    throw InputError(channel + ": " + std::to_string(keep.size()) +
                     " frame(s) with increasing frame numbers: too few to tell the mocap rate");
  }
  const WorldMarkers& a = *keep.front();
  const WorldMarkers& b = *keep.back();
  if (b.time_us <= a.time_us) {
    throw InputError(channel + ": the frames' times do not increase (first " + std::to_string(a.time_us) +
                     " us, last " + std::to_string(b.time_us) + " us): cannot tell the mocap rate");
  }
  t.method = a.method;
  t.labels = session_log::markerLabels(frames);
  t.measured_rate_hz =
      static_cast<double>(b.frame_number - a.frame_number) * 1e6 / static_cast<double>(b.time_us - a.time_us);
  const double whole = std::round(t.measured_rate_hz);
  t.rate_hz = whole > 0 && std::abs(t.measured_rate_hz - whole) <= kRateSnap * whole ? whole : t.measured_rate_hz;
  t.first_frame_number = a.frame_number;
  t.first_utime = a.time_us;
  const size_t rows = static_cast<size_t>(b.frame_number - a.frame_number + 1);
  // A row per frame number: numbers far sparser than the frames (a device that numbers in big steps, a jump) would
  // make a grid of almost nothing but missing rows.
  if (rows > kMaxRowsPerFrame * keep.size()) {
    throw InputError(channel + ": frame numbers " + std::to_string(a.frame_number) + " to " +
                     std::to_string(b.frame_number) + " for " + std::to_string(keep.size()) + " frames: more than " +
                     std::to_string(kMaxRowsPerFrame) + " frame numbers per frame in the log, not a mocap frame count");
  }
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < t.labels.size(); ++i) col[t.labels[i]] = i;
  t.utime.resize(rows);
  t.present.assign(rows, false);
  t.p.assign(rows, std::vector<Eigen::Vector3d>(t.labels.size(), Eigen::Vector3d::Constant(kNaN)));
  t.residual.assign(rows, std::vector<double>(t.labels.size(), kNaN));
  for (size_t r = 0; r < rows; ++r) {
    t.utime[r] = a.time_us + static_cast<int64_t>(std::llround(static_cast<double>(r) * 1e6 / t.rate_hz));
  }
  for (const WorldMarkers* f : keep) {
    const size_t r = static_cast<size_t>(f->frame_number - a.frame_number);
    t.present[r] = true;
    t.utime[r] = f->time_us;
    for (const Marker& m : f->markers) {
      if (!m.visible || !m.p_m.allFinite()) continue;
      const size_t c = col.at(session_log::labelOf(m));
      t.p[r][c] = m.p_m;
      t.residual[r][c] = m.residual_m;
    }
  }
  for (size_t r = 0; r < rows; ++r) {
    if (!t.present[r]) ++t.lost_frames;
    for (size_t c = 0; c < t.labels.size(); ++c) {
      if (t.p[r][c].allFinite()) continue;
      ++t.missing_samples;
      if (t.present[r]) ++t.occluded_samples;
    }
  }
  return t;
}

std::vector<Marker> rowMarkers(const MarkerTable& t, size_t row) {
  std::vector<Marker> out;
  if (!t.present.at(row)) return out;
  for (size_t c = 0; c < t.labels.size(); ++c) {
    if (!t.p[row][c].allFinite()) continue;
    Marker m;
    m.label = t.labels[c];
    m.id = static_cast<int32_t>(c);
    m.p_m = t.p[row][c];
    m.visible = true;
    m.residual_m = t.residual[row][c];
    out.push_back(m);
  }
  return out;
}

namespace {
namespace P = ezc3d::ParametersNS::GroupNS;
namespace D = ezc3d::DataNS;

/// POINT:SCALE for float data as the format asks (c3d.org, "3D Data - Floating-point Format"): negative, the largest
/// coordinate (mm) / 32000, so that the file converts to integer data; it is also the residual's step.
double c3dPointScale(const MarkerTable& t) {
  double largest = 0;
  for (const auto& row : t.p) {
    for (const Eigen::Vector3d& p : row) {
      if (p.allFinite()) largest = std::max(largest, p.cwiseAbs().maxCoeff() * kMmPerM);
    }
  }
  return largest > 0 ? -largest / 32000.0 : -1.0;
}

/// The table's rows as C3D frames, in millimetres. The 4th word of a point holds its residual / |scale| in its low
/// byte and the cameras in its high byte (none: placed markers are computed); ezc3d 1.7.2 writes its residual into
/// the high byte and its camera mask (7 bits) into the low one, so the residual goes through the mask: at most 127
/// steps of |scale| (beyond: written as 127).
std::vector<D::Frame> c3dFrames(const MarkerTable& t, double scale) {
  std::vector<D::Frame> frames;
  frames.reserve(t.p.size());
  for (size_t r = 0; r < t.p.size(); ++r) {
    D::Points3dNS::Points pts;
    for (size_t m = 0; m < t.labels.size(); ++m) {
      D::Points3dNS::Point q;
      const Eigen::Vector3d& p = t.p[r][m];
      if (p.allFinite()) {
        q.set(p.x() * kMmPerM, p.y() * kMmPerM, p.z() * kMmPerM, 0.0);
        const double steps = std::isfinite(t.residual[r][m]) ? t.residual[r][m] * kMmPerM / std::fabs(scale) : 0.0;
        q.cameraMask(static_cast<int>(std::lround(std::clamp(steps, 0.0, 127.0))));
      } else {
        q.set(0.0, 0.0, 0.0, -1.0);  // C3D's missing point: residual -1
      }
      pts.point(q);
    }
    D::Frame f;
    f.add(pts);
    frames.push_back(std::move(f));
  }
  return frames;
}

void setStrings(ezc3d::c3d& c, const std::string& group, const char* name, const std::vector<std::string>& v) {
  P::Parameter p(name);
  p.set(v);
  c.parameter(group, p);
}

/// Events [first, first + n) as the event group `group` (USED, CONTEXTS, LABELS, ..., TIMES as minutes, seconds).
void writeEventGroup(ezc3d::c3d& c, const std::string& group, const std::vector<Event>& events, size_t first,
                     size_t n) {
  std::vector<std::string> labels, contexts, descriptions, subjects;
  std::vector<int> icons, flags;
  std::vector<double> times;
  for (size_t i = first; i < first + n; ++i) {
    const Event& e = events[i];
    labels.push_back(e.label);
    contexts.push_back(e.context);
    descriptions.push_back(e.label == "Foot Strike" ? "The instant the heel strikes the ground"
                                                    : "The instant the toe leaves the ground");
    subjects.push_back("");
    icons.push_back(e.label == "Foot Strike" ? 1 : 2);
    flags.push_back(0);
    const double minutes = std::floor(e.time_s / 60.0);
    times.push_back(minutes);
    times.push_back(e.time_s - 60.0 * minutes);
  }
  P::Parameter used("USED");
  used.set(static_cast<int>(n));
  c.parameter(group, used);
  setStrings(c, group, "CONTEXTS", contexts);
  setStrings(c, group, "LABELS", labels);
  setStrings(c, group, "DESCRIPTIONS", descriptions);
  setStrings(c, group, "SUBJECTS", subjects);
  P::Parameter tp("TIMES");
  tp.set(times, {2, n});
  c.parameter(group, tp);
  P::Parameter ip("ICON_IDS");
  ip.set(icons);
  c.parameter(group, ip);
  P::Parameter gp("GENERIC_FLAGS");
  gp.set(flags);
  c.parameter(group, gp);
}

void writeEvents(ezc3d::c3d& c, const std::vector<Event>& events) {
  if (events.empty()) {
    P::Parameter used("USED");
    used.set(0);
    c.parameter("EVENT", used);
    return;
  }
  // A C3D parameter's dimension is a byte: at most kC3dMaxEvents events per group. EVENT holds the first ones (every
  // reader reads it); the rest go to EVENT2, EVENT3, ... (events.csv has them all).
  for (size_t first = 0, chunk = 0; first < events.size(); first += kC3dMaxEvents, ++chunk) {
    const std::string group = chunk == 0 ? "EVENT" : "EVENT" + std::to_string(chunk + 1);
    writeEventGroup(c, group, events, first, std::min(kC3dMaxEvents, events.size() - first));
  }
}

/// Who wrote it and what the rows are: the source channel, the method, the first frame's time and number.
void writeMocartGroup(ezc3d::c3d& c, const MarkerTable& t) {
  auto text = [&c](const char* name, const std::string& v) {
    P::Parameter p(name);
    p.set(v);
    c.parameter("MOCART", p);
  };
  text("SOURCE", t.channel);
  text("METHOD", methodName(t.method));
  text("FIRST_UTIME", std::to_string(t.first_utime));
  text("FIRST_FRAME", std::to_string(t.first_frame_number));
}
}  // namespace

void writeC3d(const std::string& path, const MarkerTable& t, const std::vector<Event>& events) {
  try {
    ezc3d::c3d c;
    c.point(t.labels);
    P::Parameter rate("RATE");
    rate.set(std::vector<double>{t.rate_hz});
    c.parameter("POINT", rate);
    P::Parameter units("UNITS");
    units.set(std::string("mm"));
    c.parameter("POINT", units);
    const double scale = c3dPointScale(t);
    P::Parameter scale_p("SCALE");
    scale_p.set(std::vector<double>{scale});
    c.parameter("POINT", scale_p);
    const std::vector<D::Frame> frames = c3dFrames(t, scale);
    c.frames(frames);
    // The header counts frames in 16 bits: a longer session says how many in POINT:LONG_FRAMES (a float, as Vicon
    // writes it), which the c3d reader and ezc3d read.
    if (frames.size() > 65535) {
      P::Parameter long_frames("LONG_FRAMES");
      long_frames.set(std::vector<double>{static_cast<double>(frames.size())});
      c.parameter("POINT", long_frames);
    }
    writeMocartGroup(c, t);
    writeEvents(c, events);
    c.write(path);
    // ezc3d 1.7.2 writes -1 as a new file's header scale factor (words 7-8) whatever POINT:SCALE says, and readers
    // check that the two agree: the header gets POINT:SCALE (an Intel float: ezc3d writes Intel files).
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    const float header_scale = static_cast<float>(scale);
    uint32_t bits;
    std::memcpy(&bits, &header_scale, 4);
    const char bytes[4] = {static_cast<char>(bits & 0xFF), static_cast<char>((bits >> 8) & 0xFF),
                           static_cast<char>((bits >> 16) & 0xFF), static_cast<char>(bits >> 24)};
    f.seekp(12);
    f.write(bytes, 4);
    if (!f) throw std::runtime_error("cannot write the header's scale factor");
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": cannot write the C3D file: " + e.what());
  }
}

void writeTrc(const std::string& path, const MarkerTable& t, Up up) {
  File f(path);
  FILE* o = f.get();
  const size_t n = t.p.size(), m = t.labels.size();
  std::fprintf(o, "PathFileType\t4\t(X/Y/Z)\t%s\n", fs::path(path).filename().c_str());
  std::fprintf(o,
               "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n");
  std::fprintf(o, "%.6g\t%.6g\t%zu\t%zu\tmm\t%.6g\t1\t%zu\n", t.rate_hz, t.rate_hz, n, m, t.rate_hz, n);
  std::fprintf(o, "Frame#\tTime");
  for (const std::string& l : t.labels) std::fprintf(o, "\t%s\t\t", l.c_str());
  std::fprintf(o, "\n\t");
  for (size_t i = 1; i <= m; ++i) std::fprintf(o, "\tX%zu\tY%zu\tZ%zu", i, i, i);
  std::fprintf(o, "\n\n");
  for (size_t r = 0; r < n; ++r) {
    std::fprintf(o, "%zu\t%.6f", r + 1, static_cast<double>(r) / t.rate_hz);
    for (size_t c = 0; c < m; ++c) {
      const Eigen::Vector3d& p = t.p[r][c];
      if (!p.allFinite()) {
        std::fputs("\t\t\t", o);
        continue;
      }
      const Eigen::Vector3d q = up == Up::kZ ? p : Eigen::Vector3d(p.x(), p.z(), -p.y());
      std::fprintf(o, "\t%.5f\t%.5f\t%.5f", q.x() * kMmPerM, q.y() * kMmPerM, q.z() * kMmPerM);
    }
    // OpenSim's tokenizer drops a line's last field when it is empty: a row ending in a missing marker gets one more
    // tab, so it still has 2 + 3 x markers fields there (a row ending in a value is left as it is).
    if (m > 0 && !t.p[r][m - 1].allFinite()) std::fputc('\t', o);
    std::fputc('\n', o);
  }
  f.close();
}

void writeEventsCsv(const std::string& path, const MarkerTable& t, const std::vector<Event>& events) {
  File f(path);
  std::fprintf(f.get(), "time_s,frame,utime_us,foot,event\n");
  for (const Event& e : events) {
    const long long frame = std::llround(e.time_s * t.rate_hz) + 1;  // 1-based, as the C3D's and TRC's rows
    const long long utime = t.first_utime + std::llround(e.time_s * 1e6);
    std::fprintf(f.get(), "%.6f,%lld,%lld,%s,%s\n", e.time_s, frame, utime, e.context.c_str(), e.label.c_str());
  }
  f.close();
}

namespace {
void tumRow(FILE* o, int64_t utime, double x, double y, double yaw) {
  std::fprintf(o, "%lld.%06lld %.6f %.6f 0 0 0 %.9f %.9f\n", static_cast<long long>(utime / 1000000),
               static_cast<long long>(utime % 1000000), x, y, std::sin(yaw / 2), std::cos(yaw / 2));
}
}  // namespace

int64_t writeTum(const std::string& path, const std::vector<CartPose>& poses) {
  File f(path);
  int64_t n = 0;
  for (const CartPose& p : poses) {
    if (!p.valid) continue;
    tumRow(f.get(), p.time_us, p.x_m, p.y_m, p.yaw_rad);
    ++n;
  }
  f.close();
  return n;
}

int64_t writeTum(const std::string& path, const std::vector<sim::TruthSample>& truth) {
  File f(path);
  for (const auto& t : truth) tumRow(f.get(), t.time_us, t.x_m, t.y_m, t.yaw_rad);
  f.close();
  return static_cast<int64_t>(truth.size());
}

int64_t writePosesCsv(const std::string& path, const std::vector<CartPose>& poses, int64_t t0_us) {
  File f(path);
  std::fprintf(f.get(),
               "utime_us,time_s,x_m,y_m,yaw_rad,forward_speed_mps,yaw_rate_radps,distance_m,sd_x_m,sd_y_m,"
               "sd_yaw_rad,stale_inputs,valid\n");
  for (const CartPose& p : poses) {
    std::fprintf(f.get(), "%lld,%.6f,%.6f,%.6f,%.9f,%.6f,%.9f,%.6f,%.6g,%.6g,%.6g,%d,%d\n",
                 static_cast<long long>(p.time_us), static_cast<double>(p.time_us - t0_us) * 1e-6, p.x_m, p.y_m,
                 p.yaw_rad, p.forward_speed_mps, p.yaw_rate_radps, p.distance_m, sdOf(p.covariance[0]),
                 sdOf(p.covariance[4]), sdOf(p.covariance[8]), p.stale_inputs, p.valid ? 1 : 0);
  }
  f.close();
  return static_cast<int64_t>(poses.size());
}

int64_t writeTruthCsv(const std::string& path, const std::vector<sim::TruthSample>& truth, int64_t t0_us) {
  File f(path);
  std::fprintf(f.get(), "utime_us,time_s,x_m,y_m,yaw_rad,forward_speed_mps,yaw_rate_radps,distance_m,stance\n");
  for (const auto& t : truth) {
    std::fprintf(f.get(), "%lld,%.6f,%.6f,%.6f,%.9f,%.6f,%.9f,%.6f,%d\n", static_cast<long long>(t.time_us),
                 static_cast<double>(t.time_us - t0_us) * 1e-6, t.x_m, t.y_m, t.yaw_rad, t.speed_mps, t.yaw_rate_radps,
                 t.distance_m, static_cast<int>(t.stance));
  }
  f.close();
  return static_cast<int64_t>(truth.size());
}

namespace {
/// Gait events from the table's markers (gait::detectEvents), as C3D events. Empty, with a note, when the feet's
/// markers are not in the table.
std::vector<Event> gaitEvents(const MarkerTable& t, const Options& opt, std::vector<std::string>& notes);
}  // namespace

namespace {
/// The progress callback's stages, counted.
class Stages {
 public:
  Stages(const Options& opt, int total) : opt_(opt), total_(total) {}
  void done() {
    if (opt_.on_progress) opt_.on_progress(std::min(++done_, total_), total_);
  }

 private:
  const Options& opt_;
  int total_;
  int done_ = 0;
};

std::string outPath(const Options& opt, const std::string& name) { return (fs::path(opt.out_dir) / name).string(); }

/// The frames to export and their channel: the smoothed ones if asked for (or, by default, if the log has them),
/// else the live ones.
std::pair<const std::vector<WorldMarkers>*, std::string> exportedFrames(const session_log::SessionLog& log,
                                                                        const std::string& log_path,
                                                                        MarkerSource source) {
  if (source == MarkerSource::kSmoothed || source == MarkerSource::kAuto) {
    if (!log.markers_world_smoothed.empty()) return {&log.markers_world_smoothed, channels::kMarkersWorldSmoothed};
    if (source == MarkerSource::kSmoothed) {
      throw ConfigError("command line", "--markers",
                        "smoothed, but " + log_path +
                            " has no MARKERS_WORLD_SMOOTHED (run mocart-offline on it first, or --markers live)");
    }
  }
  if (!log.markers_world.empty()) return {&log.markers_world, channels::kMarkersWorld};
  throw InputError(log_path +
                   ": no MARKERS_WORLD or MARKERS_WORLD_SMOOTHED frames: no markers to export (a log with MOCAP "
                   "frames gets them from mocart-offline)");
}

void summarize(const MarkerTable& t, Summary& s) {
  s.channel = t.channel;
  s.method = t.method;
  s.frames = t.p.size();
  s.markers = t.labels.size();
  s.rate_hz = t.rate_hz;
  s.lost_frames = t.lost_frames;
  s.missing_samples = t.missing_samples;
  s.occluded_samples = t.occluded_samples;
  s.out_of_order = t.out_of_order;
}

/// markers.c3d (with events.csv) and markers.trc: three stages.
void exportMarkers(const session_log::SessionLog& log, const std::string& log_path, const Options& opt, Stages& stages,
                   Summary& s) {
  const auto [frames, channel] = exportedFrames(log, log_path, opt.markers);
  // The frames' channel in either form: the legacy one, or its _POINTS and _LAYOUT channels (compact_markers.hpp).
  for (const std::string& c : {channel, channel + "_POINTS", channel + "_LAYOUT"}) {
    const auto j = log.skipped.find(c);
    if (j == log.skipped.end()) continue;
    for (const auto& [why, n] : j->second) s.junk_frames += n.n;
    s.warnings.push_back(c + ": " + session_log::describeJunk(j->second, log.first_timestamp_us, true) +
                         " left out: the files hold the " + std::to_string(frames->size()) + " good frames");
  }
  const MarkerTable t = buildTable(*frames, channel);
  summarize(t, s);
  std::vector<Event> events;
  if (opt.events) events = gaitEvents(t, opt, s.notes);
  for (const Event& e : events) (e.label == "Foot Strike" ? s.foot_strikes : s.foot_offs)++;
  if (events.size() > kC3dMaxEvents && wants(opt, Format::kC3d)) {
    s.notes.push_back("markers.c3d: " + std::to_string(events.size()) + " events, the first " +
                      std::to_string(kC3dMaxEvents) +
                      " in EVENT (a C3D parameter holds at most 255; the readers show those), the rest in EVENT2, "
                      "EVENT3, ...; events.csv has every one");
  }
  stages.done();
  if (wants(opt, Format::kC3d)) {
    writeC3d(outPath(opt, "markers.c3d"), t, events);
    s.files.emplace_back(outPath(opt, "markers.c3d"), static_cast<int64_t>(t.p.size()));
    if (opt.events) {
      writeEventsCsv(outPath(opt, "events.csv"), t, events);
      s.files.emplace_back(outPath(opt, "events.csv"), static_cast<int64_t>(events.size()));
    }
  }
  stages.done();
  if (wants(opt, Format::kTrc)) {
    writeTrc(outPath(opt, "markers.trc"), t, opt.trc_up);
    s.files.emplace_back(outPath(opt, "markers.trc"), static_cast<int64_t>(t.p.size()));
  }
  stages.done();
}

/// <method>.tum/.csv per pose channel and ground_truth.tum/.csv: a stage per method and one for the truth.
void exportTrajectories(const session_log::SessionLog& log, const std::string& log_path, const Options& opt,
                        bool marker_formats, Stages& stages, Summary& s) {
  if (log.poses.empty() && log.truth.empty()) {
    if (!marker_formats) throw InputError(log_path + ": no CART_POSE_* and no GROUND_TRUTH: no trajectory to export");
    s.notes.push_back("no CART_POSE_* and no GROUND_TRUTH: no trajectory written");
  }
  const int64_t t0 = log.info && log.info->start_utime > 0 ? log.info->start_utime : log.first_timestamp_us;
  for (const auto& [method, poses] : log.poses) {
    const std::string name = methodName(method);
    if (wants(opt, Format::kTum)) {
      const int64_t n = writeTum(outPath(opt, name + ".tum"), poses);
      s.files.emplace_back(outPath(opt, name + ".tum"), n);
      if (n < static_cast<int64_t>(poses.size())) {
        s.notes.push_back(name + ".tum: " + std::to_string(static_cast<int64_t>(poses.size()) - n) +
                          " poses not valid yet (method initialising) left out; the CSV keeps them, valid = 0");
      }
    }
    if (wants(opt, Format::kCsv))
      s.files.emplace_back(outPath(opt, name + ".csv"), writePosesCsv(outPath(opt, name + ".csv"), poses, t0));
    stages.done();
  }
  if (log.truth.empty()) {
    s.notes.push_back("no GROUND_TRUTH in the log: no ground_truth.tum/.csv");
    return;
  }
  if (wants(opt, Format::kTum))
    s.files.emplace_back(outPath(opt, "ground_truth.tum"), writeTum(outPath(opt, "ground_truth.tum"), log.truth));
  if (wants(opt, Format::kCsv)) {
    s.files.emplace_back(outPath(opt, "ground_truth.csv"),
                         writeTruthCsv(outPath(opt, "ground_truth.csv"), log.truth, t0));
  }
  stages.done();
}
}  // namespace

Summary run(const std::string& log_path, const Options& opt) {
  const bool marker_formats = wants(opt, Format::kC3d) || wants(opt, Format::kTrc);
  const bool trajectories = wants(opt, Format::kCsv) || wants(opt, Format::kTum);
  session_log::ReadOptions ro;
  ro.markers = marker_formats;
  ro.mocap = false;
  ro.truth_markers = false;
  const session_log::SessionLog log = session_log::read(log_path, ro);
  // Stages: the read, the marker table and events, then each file (approximately: one per format and method).
  Stages stages(opt, 1 + (marker_formats ? 3 : 0) +
                         (trajectories ? static_cast<int>(log.poses.size() + (log.truth.empty() ? 0 : 1)) : 0));
  stages.done();
  Summary s;
  s.skipped = session_log::skippedReport(log);
  for (const auto& [c, by] : log.skipped) {
    if (marker_formats && (c == channels::kMarkersWorld || c == channels::kMarkersWorldSmoothed ||
                           c == channels::kMarkersWorldPoints || c == channels::kMarkersWorldSmoothedPoints))
      continue;
    const bool trajectory = methodByChannel(c) || c == channels::kGroundTruth;
    if (trajectories && trajectory)
      s.warnings.push_back(c + ": " + session_log::describeJunk(by, log.first_timestamp_us, true) + " left out");
  }
  fs::create_directories(opt.out_dir);
  if (marker_formats) exportMarkers(log, log_path, opt, stages, s);
  if (trajectories) exportTrajectories(log, log_path, opt, marker_formats, stages, s);
  return s;
}

std::string render(const Summary& s) {
  std::ostringstream o;
  if (!s.channel.empty()) {
    o << "markers: " << s.channel << " (placed with " << methodName(s.method) << " poses): " << s.frames
      << " frames at " << fmt("%.6g", s.rate_hz) << " Hz, " << s.markers << " markers, " << s.lost_frames
      << " lost frames, " << s.missing_samples << " missing samples (" << s.occluded_samples << " occluded)";
    if (s.out_of_order) o << ", " << s.out_of_order << " frames out of order skipped";
    o << "\n";
    o << "gait events: " << s.foot_strikes << " foot strikes, " << s.foot_offs << " foot offs\n";
  }
  for (const auto& [path, rows] : s.files) o << "wrote " << path << " (" << rows << " rows)\n";
  for (const std::string& n : s.notes) o << "note: " << n << "\n";
  for (const std::string& w : s.warnings) o << "WARNING: junk in the log: " << w << "\n";
  if (!s.skipped.empty()) o << "skipped:\n" << s.skipped;
  return o.str();
}

namespace {
std::vector<Event> gaitEvents(const MarkerTable& t, const Options& opt, std::vector<std::string>& notes) {
  // The feet's labels in the table: without a marker of each foot there are no events.
  auto seen = [&t](const std::vector<std::string>& foot) {
    std::vector<std::string> out;
    for (const std::string& l : foot) {
      if (std::find(t.labels.begin(), t.labels.end(), l) != t.labels.end()) out.push_back(l);
    }
    return out;
  };
  if (seen(opt.left_foot).empty() || seen(opt.right_foot).empty()) {
    notes.push_back("gait events: none, the markers have no label of the left foot (" + join(opt.left_foot) +
                    ") or of the right foot (" + join(opt.right_foot) + "; estimator.foot in the session file)");
    return {};
  }
  std::vector<gait::GaitFrame> frames;
  frames.reserve(t.p.size());
  for (size_t r = 0; r < t.p.size(); ++r) {
    if (t.present[r]) frames.push_back({t.utime[r], rowMarkers(t, r)});
  }
  std::vector<Event> out;
  for (const gait::GaitEvent& e : gait::detectEvents(frames, {opt.left_foot, opt.right_foot})) {
    if (e.foot != Foot::kLeft && e.foot != Foot::kRight) continue;
    out.push_back({static_cast<double>(e.time_us - t.first_utime) * 1e-6,
                   e.kind == gait::EventKind::kFootStrike ? "Foot Strike" : "Foot Off",
                   e.foot == Foot::kLeft ? "Left" : "Right"});
  }
  return out;
}
}  // namespace

}  // namespace mocart::tools::exporter
