#include "vibration_log.hpp"

#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/convert.hpp"
#include "mocart/io/regex.hpp"
#include "mocart/io/session_reader.hpp"
#include "mocart/logio.hpp"
#include "mocart/reporting/plots.hpp"

#include <mocart/vibration_t.hpp>

#include <filesystem>

namespace mocart::eval::vibration {

SessionVibration analyseLog(const std::string& path, const Options& opt, const std::string& report_dir) {
  SessionVibration sv;
  sv.log_path = path;
  sv.options = opt;
  sv.session = std::filesystem::path(path).filename().string();
  if (sv.session.size() > 7 && sv.session.compare(sv.session.size() - 7, 7, ".lcmlog") == 0)
    sv.session.resize(sv.session.size() - 7);
  std::vector<WorldMarkers> world, smoothed;
  std::map<int64_t, Offset> live, offline;
  io::SessionReader r(path);  // with its input, when it names one
  LogEvent ev;
  // Either form of each (the legacy channel, or _POINTS with _LAYOUT): frames in log order.
  compact::MarkerChannel live_in(channels::kMarkersWorld), smoothed_in(channels::kMarkersWorldSmoothed);
  while (r.next(ev)) {
    const bool w = live_in.formOf(ev.channel) != compact::MarkerChannel::Form::kNone;
    const bool ws = smoothed_in.formOf(ev.channel) != compact::MarkerChannel::Form::kNone;
    const bool v = ev.channel == channels::kVibration, vs = ev.channel == channels::kVibrationSmoothed;
    if (w || ws) {
      auto& into = w ? world : smoothed;
      const bool ok = (w ? live_in : smoothed_in)
                          .feedWorld(ev.channel, ev.data.data(), ev.data.size(),
                                     [&](const WorldMarkers& m, int64_t) { into.push_back(m); });
      if (!ok) ++sv.undecodable;
    } else if (v || vs) {
      if (auto m = decode<vibration_t>(ev.data.data(), ev.data.size())) {
        Offset o;
        o.applied = m->applied && m->valid;
        o.offset_m = Eigen::Vector3d(m->offset_m[0], m->offset_m[1], m->offset_m[2]);
        (v ? live : offline)[m->frame_number] = o;
        ++(v ? sv.vibration_messages : sv.smoothed_messages);
        if (o.applied) ++(v ? sv.vibration_applied : sv.smoothed_applied);
      } else {
        ++sv.undecodable;
      }
    }
  }
  tools::channelRegex(opt.stationary, "--stationary");  // a bad regex is a command-line error (exit 2)
  measureSession(sv, world, smoothed, live, offline);
  if (sv.markers.empty()) return sv;
  if (!report_dir.empty()) {
    std::vector<std::pair<std::string, const signal::Spectrum*>> curves;
    for (const Source& s : sv.sources) {
      if (s.spectrum.segments > 0) curves.push_back({s.name, &s.spectrum});
    }
    if (!curves.empty()) {
      sv.spectrum_png = "vibration_spectrum_" + sv.session + ".png";
      plotSpectra(curves, opt.cutoff_hz, report_dir + "/" + sv.spectrum_png,
                  sv.session + ": stationary markers' position PSD (x+y+z)");
    }
  }
  return sv;
}

}  // namespace mocart::eval::vibration
