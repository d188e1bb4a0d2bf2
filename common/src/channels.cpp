#include "mocart/channels.hpp"

#include <mutex>

namespace mocart::channels {

namespace {
std::mutex table_mutex;
}

const std::vector<Info>& all() {
  // Rebuilt (under a lock) only when the registry changed: at the first call and after addMethod/removeMethod,
  // which happen before any thread starts (registry.hpp). References stay valid until the registry changes.
  static std::vector<Info> table;
  static int generation = -1;
  std::lock_guard<std::mutex> lock(table_mutex);
  if (generation != registryGeneration()) {
    table.clear();
    for (const InputInfo& i : kInputs) {
      table.push_back({i.channel, i.type, Role::kSensor, std::string("mocart-") + i.name, "bus", true});
    }
    for (const MethodInfo& m : methods()) {
      table.push_back({m.channel, "mocart.cart_pose_t", Role::kEstimate, "mocart-estimator", "bus", true});
    }
    const std::vector<Info> rest = {
        {kMarkersWorld, "mocart.markers_world_t", Role::kEstimate, "mocart-estimator", "bus", true},
        {kMarkersWorldSmoothed, "mocart.markers_world_t", Role::kEstimate, "mocart-offline", "log", true},
        {kVibration, "mocart.vibration_t", Role::kEstimate, "mocart-estimator", "bus", true},
        {kVibrationSmoothed, "mocart.vibration_t", Role::kEstimate, "mocart-offline", "log", true},
        {kEstimatorAck, "mocart.estimator_ack_t", Role::kEstimate, "mocart-estimator", "bus"},
        {kGroundTruth, "mocart.ground_truth_t", Role::kTruth, "mocart-mocap (simulation)", "bus", true},
        {kSessionInfo, "mocart.session_info_t", Role::kTruth, "mocart-mocap (simulation)", "bus"},
        {kCartSession, "mocart.cart_session_t", Role::kHealth, "mocart-cart", "bus"},
        {kStatusPattern, "mocart.status_t", Role::kHealth, "every process", "bus", false, true},
        {kStatusLegacy, "mocart.status_t", Role::kHealth, "every process (older logs)", "bus"},
        {kClockPing, "mocart.clock_ping_t", Role::kHealth, "every process", "bus"},
        {kClockPong, "mocart.clock_pong_t", Role::kHealth, "mocart-record (the clock reference)", "bus"},
        {kRawGyro, "mocart.raw_bytes_t", Role::kRaw, "mocart-gyro", "bus", true},
        {kRawEncoders, "mocart.raw_bytes_t", Role::kRaw, "mocart-encoders", "bus", true},
        {kRawMocap, "mocart.raw_bytes_t", Role::kRaw, "mocart-mocap", "bus", true},
        {kLogMetadata, "mocart.log_metadata_t", Role::kRecorder, "mocart-record", "log"},
        {kRecorderStatus, "mocart.recorder_status_t", Role::kRecorder, "mocart-record", "bus + log"},
        {kRecorderSummary, "mocart.recorder_status_t", Role::kRecorder, "mocart-record", "log"},
    };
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

}  // namespace mocart::channels
