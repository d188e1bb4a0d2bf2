#include "mocart/channels.hpp"

#include "mocart/sim/scenario.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <mutex>

namespace mocart::channels {

namespace {
std::mutex table_mutex;
constexpr const char* kLayoutNote =
    "and before the first frame and whenever the markers change: the labels and ids of the _POINTS frames "
    "(lcmtypes/README.md, compact marker channels)";

Info row(const char* name, const char* type, Role role, const char* publisher, const char* where, bool numbered) {
  Info i;
  i.name = name;
  i.type = type;
  i.role = role;
  i.publisher = publisher;
  i.where = where;
  i.numbered = numbered;
  return i;
}
/// A steady rate (a live program's, when `live`).
Info steady(Info i, double hz, bool sim_time, const char* key, const char* note, bool live) {
  i.hz = hz;
  i.sim_time = sim_time;
  i.rate_key = key;
  i.rate_note = note;
  i.live = live;
  return i;
}
/// Exactly one message per message of `source` (always on a live bus when `live`).
Info follows(Info i, const char* source, const char* note, bool live) {
  i.per = source;
  i.rate_note = note;
  i.live = live;
  return i;
}
/// No steady rate: when it is published, in words.
Info when(Info i, const char* note) {
  i.rate_note = note;
  return i;
}

/// The simulation's default rate of an input (sim.<input>.rate_hz), 0 for an input it does not simulate.
double inputRateHz(Stream s) {
  const sim::ScenarioConfig d;
  switch (s) {
    case Stream::kEncoders: return d.encoders.rate_hz;
    case Stream::kGyro: return d.gyro.rate_hz;
    case Stream::kMocap: return d.mocap.rate_hz;
  }
  return 0;
}

/// An input: its driver's channel, at the simulation's rate (a sensor the simulation does not have: no rate).
Info inputRow(const InputInfo& in) {
  Info i = row(in.channel, in.type, Role::kSensor, "", "bus", true);
  i.publisher = std::string("mocart-") + in.name;
  const double hz = inputRateHz(in.stream);
  if (hz <= 0) return i;
  const std::string key = std::string("sim.") + in.name + ".rate_hz";
  return steady(i, hz, true, key.c_str(), in.stream == Stream::kMocap ? "one message per frame" : "", true);
}
/// A compact input's layouts, and the channel it came on before (read, no longer published).
std::vector<Info> inputCompanionRows(const InputInfo& in) {
  std::vector<Info> rows;
  const std::string publisher = std::string("mocart-") + in.name;
  if (in.layout_channel) {
    rows.push_back(
        steady(row(in.layout_channel, "mocart.marker_layout_t", Role::kSensor, publisher.c_str(), "bus", true), 1.0,
               true, "", kLayoutNote, true));
  }
  if (in.legacy_channel) {
    const std::string note = std::string("before issue 27 (labels in every frame); still read, no longer published: ") +
                             in.channel + " replaced it";
    rows.push_back(
        when(row(in.legacy_channel, in.legacy_type, Role::kSensor, publisher.c_str(), "log", true), note.c_str()));
  }
  return rows;
}

/// A method's poses: one per message of the input that clocks it (the encoders for the odometry and the filters that
/// use them, else the mocap frames); a smoother's only at the end of a log, by mocart-offline.
Info methodRow(const MethodInfo& m) {
  const bool clocked_by_encoders = (m.inputs & inputBit(Stream::kEncoders)) != 0;
  Info i = row(m.channel, "mocart.cart_pose_t", Role::kEstimate, m.offline_only ? "mocart-offline" : "mocart-estimator",
               m.offline_only ? "log" : "bus", true);
  std::string note = m.summary;
  if (m.offline_only) note += "; all at the end of the log, not with `--no-smooth`";
  i.per = input(clocked_by_encoders ? Stream::kEncoders : Stream::kMocap).channel;
  i.rate_note = note;
  i.live = !m.offline_only;
  return i;
}

/// The compact world-marker channels of one kind (MARKERS_WORLD or MARKERS_WORLD_SMOOTHED): points, layouts, the old.
void worldMarkerRows(std::vector<Info>& rows, const char* points, const char* layout, const char* legacy,
                     const char* publisher, const char* where, const char* note, bool live) {
  rows.push_back(follows(row(points, "mocart.markers_world_points_t", Role::kEstimate, publisher, where, true),
                         kMocapPoints, note, live));
  rows.push_back(steady(row(layout, "mocart.marker_layout_t", Role::kEstimate, publisher, where, true), 1.0, true, "",
                        kLayoutNote, live));
  const std::string old_note =
      std::string("before issue 27 (labels in every frame); still read, no longer written: ") + points + " replaced it";
  rows.push_back(
      when(row(legacy, "mocart.markers_world_t", Role::kEstimate, publisher, "log", true), old_note.c_str()));
}

std::vector<Info> otherRows() {
  const std::string status_note =
      "each process on its own channel: NAME is $MOCART_PROCESS_NAME upper-cased, else the program name without "
      "`mocart-` (STATUS_ESTIMATOR, STATUS_GYRO, STATUS_RECORD)";
  std::vector<Info> rows;
  worldMarkerRows(rows, kMarkersWorldPoints, kMarkersWorldLayout, kMarkersWorld, "mocart-estimator", "bus",
                  "placed with the poses of `estimator.markers_method`", true);
  worldMarkerRows(rows, kMarkersWorldSmoothedPoints, kMarkersWorldSmoothedLayout, kMarkersWorldSmoothed,
                  "mocart-offline", "log",
                  "at the end of the log, placed with the smoothed variant (`<method>_smoothed`) of "
                  "`estimator.markers_method`; none if it has none or with `--no-smooth`",
                  false);
  std::vector<Info> rest = {
      when(row(kVibration, "mocart.vibration_t", Role::kEstimate, "mocart-estimator", "bus", true),
           "one per MOCAP frame with a vibration reference marker in view (a fiducial or "
           "`estimator.vibration.stationary_labels`): the cameras' shake, live (causal) estimate, removed from that "
           "frame when `applied` (docs/vibration_removal.md); none without references"),
      when(row(kVibrationSmoothed, "mocart.vibration_t", Role::kEstimate, "mocart-offline", "log", true),
           "one per MOCAP frame with a reference in view that has a smoothed pose, at the end of the log: the "
           "two-sided estimate removed from MARKERS_WORLD_SMOOTHED when `applied`; not with `--no-smooth`"),
      when(row(kEstimatorAck, "mocart.estimator_ack_t", Role::kEstimate, "mocart-estimator", "bus", false),
           "one per sensor message consumed (lockstep replay)"),
      steady(row(kGroundTruth, "mocart.ground_truth_t", Role::kTruth, "mocart-mocap --sim", "bus", true),
             sim::ScenarioConfig{}.truth_rate_hz, true, "sim.truth_rate_hz", "simulation only", false),
      steady(row(kSessionInfo, "mocart.session_info_t", Role::kTruth, "mocart-mocap --sim", "bus", false), 1.0, true,
             "", "simulation only", false),
      when(row(kCartSession, "mocart.cart_session_t", Role::kHealth, "mocart-cart", "bus", false),
           "4 Hz while it brings a cart up and while it watches it (docs/cart.md)"),
      [&] {
        Info i = steady(row(kStatusPattern, "mocart.status_t", Role::kHealth, "every process", "bus", false), 1.0,
                        false, "", status_note.c_str(), false);
        i.pattern = true;
        return i;
      }(),
      steady(row(kStatusLegacy, "mocart.status_t", Role::kHealth, "every process", "bus", false), 1.0, false, "",
             "all on one channel: logs made before STATUS_<NAME> (read by `mocart-loginfo`)", false),
      when(row(kClockPing, "mocart.clock_ping_t", Role::kHealth, "every process but mocart-record", "bus", false),
           "about 1 Hz per process (docs/processes.md, Health and clocks)"),
      when(row(kClockPong, "mocart.clock_pong_t", Role::kHealth, "mocart-record", "bus", false),
           "one per CLOCK_PING, at once (the recorder is the clock reference)"),
      when(row(kRawGyro, "mocart.raw_bytes_t", Role::kRaw, "mocart-gyro", "bus", true),
           "one per read from the device, with raw capture on"),
      when(row(kRawEncoders, "mocart.raw_bytes_t", Role::kRaw, "mocart-encoders", "bus", true),
           "one per read from the device, with raw capture on"),
      when(row(kRawMocap, "mocart.raw_bytes_t", Role::kRaw, "mocart-mocap", "bus", true),
           "one per read from the device, with raw capture on"),
      when(row(kLogMetadata, "mocart.log_metadata_t", Role::kRecorder, "mocart-record", "log", false),
           "the first event of every log file"),
      when(row(kLogChunk, "mocart.log_chunk_t", Role::kRecorder, "every mocart log writer", "log", false),
           "consecutive events of the log packed into one (lcmtypes/README.md, log chunks): mocart's readers give back "
           "the events; stock lcm-logplayer replays the chunk, which mocart-estimator unpacks"),
      when(row(kLogSource, "mocart.log_source_t", Role::kRecorder, "mocart-offline", "log", false),
           "the first event of mocart-offline's output without `--with-inputs`: the input log it was computed from, "
           "which readers of the session read with it"),
      steady(row(kRecorderStatus, "mocart.recorder_status_t", Role::kRecorder, "mocart-record", "bus + log", false),
             1.0 / kRecorderStatusDefaultS, false, "--status-s", "and last in a file closed by a split", true),
      when(row(kRecorderSummary, "mocart.recorder_status_t", Role::kRecorder, "mocart-record", "log", false),
           "once, the last event of a cleanly stopped recording"),
  };
  rows.insert(rows.end(), rest.begin(), rest.end());
  return rows;
}
}  // namespace

const std::vector<Info>& all() {
  // Rebuilt (under a lock) only when the registry changed: at the first call and after addMethod/removeMethod,
  // which happen before any thread starts (registry.hpp). References stay valid until the registry changes.
  static std::vector<Info> table;
  static int generation = -1;
  std::lock_guard<std::mutex> lock(table_mutex);
  if (generation != registryGeneration()) {
    table.clear();
    for (const InputInfo& i : kInputs) {
      table.push_back(inputRow(i));
      for (Info& c : inputCompanionRows(i)) table.push_back(std::move(c));
    }
    for (const MethodInfo& m : methods()) table.push_back(methodRow(m));
    const std::vector<Info> rest = otherRows();
    table.insert(table.end(), rest.begin(), rest.end());
    generation = registryGeneration();
  }
  return table;
}

namespace {
/// PREFIX<NAME> -> PREFIX
std::string_view patternPrefix(const Info& i) {
  const std::string_view n = i.name;
  return n.substr(0, n.find('<'));
}
bool matchesPattern(const Info& i, std::string_view name) {
  const std::string_view p = patternPrefix(i);
  if (name.size() <= p.size() || name.substr(0, p.size()) != p) return false;
  for (char c : name.substr(p.size())) {
    if (!((c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_')) return false;
  }
  return true;
}
}  // namespace

const Info* find(std::string_view name) {
  for (const Info& i : all()) {
    if (i.pattern ? matchesPattern(i, name) : i.name == name) return &i;
  }
  return nullptr;
}

std::string statusChannel(std::string_view name) {
  std::string c = kStatusPrefix;
  for (char ch : name) {
    if (ch >= 'a' && ch <= 'z') ch = static_cast<char>(ch - 'a' + 'A');
    c += ((ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9')) ? ch : '_';
  }
  return c;
}

bool isStatusChannel(std::string_view c) {
  return c == kStatusLegacy || (c.size() > 7 && c.substr(0, 7) == kStatusPrefix && hasRole(c, Role::kHealth));
}

std::string regexOf(Role r) {
  std::string re;
  for (const Info& i : all()) {
    if (i.role != r) continue;
    if (!re.empty()) re += '|';
    re += i.pattern ? std::string(patternPrefix(i)) + "[A-Z0-9_]+" : i.name;
  }
  return re.empty() ? std::string("$^") : "(" + re + ")";  // grouped: LCM anchors the whole pattern
}

namespace {
const char* roleName(Role r) {
  switch (r) {
    case Role::kSensor: return "sensor";
    case Role::kEstimate: return "estimate";
    case Role::kTruth: return "truth";
    case Role::kHealth: return "health";
    case Role::kRaw: return "raw";
    case Role::kRecorder: return "recorder";
  }
  return "";
}

std::string publisherCell(const Info& i) {
  std::string c = i.publisher.rfind("mocart-", 0) == 0 ? "`" + i.publisher + "`" : i.publisher;
  if (i.where == "log") c += ", written into the log only";
  if (i.where == "bus + log") c += ", into the log and on the bus";
  return c;
}

std::string rateCell(const Info& i) {
  std::vector<std::string> parts;
  if (i.hz > 0) {
    char b[64];
    std::snprintf(b, sizeof b, "%g Hz of %s time", i.hz, i.sim_time ? "simulated" : "wall");
    parts.push_back(std::string(b) + (i.rate_key.empty() ? "" : " (`" + i.rate_key + "`)"));
  }
  if (!i.per.empty()) parts.push_back("one per " + i.per + " message");
  if (!i.rate_note.empty()) parts.push_back(i.rate_note);
  std::string c;
  for (const auto& p : parts) c += (c.empty() ? "" : "; ") + p;
  return c;
}
}  // namespace

std::string markdownTable() {
  std::string t = "| channel | type | publisher | rate (default) |\n|---|---|---|---|\n";
  for (const Info& i : all()) {
    const std::string type = i.type.substr(i.type.find('.') + 1);
    t += "| `" + i.name + "` | `" + type + "` | " + publisherCell(i) + " | " + rateCell(i) + " |\n";
  }
  return t;
}

std::string json() {
  nlohmann::json rows = nlohmann::json::array();
  for (const Info& i : all()) {
    rows.push_back({{"name", i.name},
                    {"type", i.type},
                    {"role", roleName(i.role)},
                    {"publisher", i.publisher},
                    {"where", i.where},
                    {"numbered", i.numbered},
                    {"pattern", i.pattern},
                    {"hz", i.hz},
                    {"sim_time", i.sim_time},
                    {"rate_key", i.rate_key},
                    {"per", i.per},
                    {"rate_note", i.rate_note},
                    {"live", i.live}});
  }
  // The methods too, for the Python tools that draw them (mocart-view): the registry's name, channel, id and colour.
  nlohmann::json ms = nlohmann::json::array();
  for (const MethodInfo& m : methods()) {
    ms.push_back({{"name", m.name},
                  {"channel", m.channel},
                  {"id", static_cast<int>(m.id)},
                  {"colour", {m.colour.r, m.colour.g, m.colour.b}},
                  {"offline_only", m.offline_only},
                  {"straight_paths_only", m.straight_paths_only}});
  }
  return nlohmann::json{{"channels", rows}, {"methods", ms}}.dump(1) + "\n";
}

}  // namespace mocart::channels
