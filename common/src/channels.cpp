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
        {kEstimatorAck, "mocart.estimator_ack_t", Role::kEstimate, "mocart-estimator", "bus"},
        {kGroundTruth, "mocart.ground_truth_t", Role::kTruth, "mocart-mocap (simulation)", "bus", true},
        {kSessionInfo, "mocart.session_info_t", Role::kTruth, "mocart-mocap (simulation)", "bus"},
        {kCartSession, "mocart.cart_session_t", Role::kHealth, "mocart-cart", "bus"},
        {kStatus, "mocart.status_t", Role::kHealth, "every process", "bus"},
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

const Info* find(std::string_view name) {
  for (const Info& i : all()) {
    if (i.name == name) return &i;
  }
  return nullptr;
}

std::string regexOf(Role r) {
  std::string re;
  for (const Info& i : all()) {
    if (i.role != r) continue;
    if (!re.empty()) re += '|';
    re += i.name;
  }
  return re.empty() ? std::string("$^") : "(" + re + ")";  // grouped: LCM anchors the whole pattern
}

}  // namespace mocart::channels
