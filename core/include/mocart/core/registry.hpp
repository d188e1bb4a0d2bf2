// The one registry of the estimator's inputs and methods: ids, names, channels, plot colours and how each method is
// made. Everything that needs a name, a bit, a channel or a colour of an input or a method takes it from here: the
// estimator, EstimatorNode's counters, the config loader, the channel table (bus/channels.hpp), playback,
// loginfo, logdiff, eval and its plots. docs/contributing.md shows how to add a method or a sensor.
// Plain data: the channel names are strings the bus layer (bus/) reads; nothing here knows the bus.
#pragma once

#include "mocart/core/samples.hpp"

#include <cstdint>
#include <list>
#include <memory>
#include <string_view>
#include <variant>

namespace mocart {

class EstimationMethod;
struct EstimatorConfig;

// ---- Inputs -------------------------------------------------------------------------------------------------------

/// The estimator's input streams. The order is the processing order at equal instants: a gyro sample ending at t
/// belongs to the encoder interval ending at t, and a mocap frame at t is placed with the pose at t.
enum class Stream : int { kGyro = 0, kEncoders = 1, kMocap = 2 };
constexpr int kNumStreams = 3;

/// One input of any stream: the alternative's index is its Stream.
using EstimatorInput = std::variant<GyroSample, EncoderSample, MocapFrame>;
static_assert(std::variant_size_v<EstimatorInput> == kNumStreams);

struct InputInfo {
  Stream stream;
  const char* name;          ///< in counters (received_<name>), config (estimator.inputs) and reports
  const char* channel;       ///< the bus channel it arrives on
  const char* type;          ///< its LCM type
  int32_t stale_bit;         ///< its bit in CartPose::stale_inputs (cart_pose_t.STALE_*)
  bool expected_by_default;  ///< waited for by the time order unless estimator.inputs says otherwise
  /// A compact input (issue 27): the channel of the layouts its frames refer to (marker_layout_t), nullptr if none.
  const char* layout_channel = nullptr;
  /// The channel and type it arrived on before, still read (logs, old drivers), nullptr if none.
  const char* legacy_channel = nullptr;
  const char* legacy_type = nullptr;
};

/// Indexed by Stream.
inline constexpr InputInfo kInputs[kNumStreams] = {
    {Stream::kGyro, "gyro", "GYRO", "mocart.gyro_t", 2, true},
    {Stream::kEncoders, "encoders", "ENCODERS", "mocart.encoders_t", 1, true},
    {Stream::kMocap, "mocap", "MOCAP_POINTS", "mocart.mocap_points_t", 4, true, "MOCAP_LAYOUT", "MOCAP",
     "mocart.mocap_frame_t"},
};
constexpr const InputInfo& input(Stream s) { return kInputs[static_cast<int>(s)]; }
inline Stream streamOf(const EstimatorInput& in) { return static_cast<Stream>(in.index()); }
/// A set of inputs: bit i is Stream i (MethodInfo::inputs).
using InputSet = uint8_t;
constexpr InputSet inputBit(Stream s) { return static_cast<InputSet>(1u << static_cast<int>(s)); }
constexpr InputSet kEncodersIn = inputBit(Stream::kEncoders), kGyroIn = inputBit(Stream::kGyro),
                   kMocapIn = inputBit(Stream::kMocap);
constexpr InputSet kAllInputs = static_cast<InputSet>((1u << kNumStreams) - 1);
constexpr InputSet operator|(Stream a, Stream b) { return static_cast<InputSet>(inputBit(a) | inputBit(b)); }
/// The input on this channel (its own, its layout channel or its legacy one), nullptr if none.
const InputInfo* inputByChannel(std::string_view channel);
const InputInfo* inputByName(std::string_view name);

// ---- Methods ------------------------------------------------------------------------------------------------------

/// A method's id: cart_pose_t.method on the wire (cart_pose_t.METHOD_*). The paper's four are named here; a
/// method added later takes the next number (a row below and a METHOD_ constant in lcmtypes/mocart/cart_pose_t.lcm).
enum class Method : int8_t {
  kFoot = 1,
  kFootRaw = 2,
  kOdom = 3,
  kGyro = 4,
  kFused = 5,          ///< the fused filter (fused.hpp)
  kFusedSmoothed = 6,  ///< the fused filter smoothed over the whole recording (offline, finish())
  kFootSmoothed = 7,   ///< foot's speed filter smoothed over the whole recording (offline, FootMethod::finish)
  kGyroClosed = 8,     ///< gyro with a closed path's end constraint spread over it (offline, docs/closed_path.md)
  kFusedClosed = 9,    ///< fused smoothed with a closed path's end constraint (offline, docs/closed_path.md)
};

struct Rgb {
  uint8_t r, g, b;
};

/// Makes the object that computes a method's poses from the estimator's configuration.
using MethodFactory = std::unique_ptr<EstimationMethod> (*)(const EstimatorConfig&);

struct MethodInfo {
  Method id;
  const char* name;          ///< in config (estimator.markers_method), reports, plots, counters
  const char* channel;       ///< the channel its poses are published on (mocart.cart_pose_t)
  Rgb colour;                ///< in every plot
  bool straight_paths_only;  ///< valid on straight paths only (the evaluation skips it on closed paths)
  const char* summary;       ///< one line for reports and docs
  /// Makes its object; nullptr if another row's object also produces this method's poses (foot makes foot_raw).
  MethodFactory make;
  /// Its poses exist only at the end of a recorded session (EstimationMethod::finish, mocart-offline): a smoother.
  /// Such a method cannot place the live markers (estimator.markers_method).
  bool offline_only;
  /// The inputs its poses are computed from: the estimator time-orders each method over these alone, so a method
  /// never waits for an input it does not use (docs/processes.md, Time order, per method). A row added without it uses
  /// all.
  InputSet inputs = kAllInputs;
  /// Its poses place the world-fixed references of the shake removal (core/vibration.hpp): a smooth method whose
  /// pose never jumps at a fix. One row has it; the estimator runs that method beside any lane that removes the shake.
  bool shake_reference = false;
};

std::unique_ptr<EstimationMethod> makeFootMethod(const EstimatorConfig& c);
std::unique_ptr<EstimationMethod> makeOdomMethod(const EstimatorConfig& c);
std::unique_ptr<EstimationMethod> makeGyroMethod(const EstimatorConfig& c);
std::unique_ptr<EstimationMethod> makeFusedMethod(const EstimatorConfig& c);

/// The built-in methods, in report order.
inline constexpr MethodInfo kBuiltinMethods[] = {
    {Method::kFootRaw,
     "foot_raw",
     "CART_POSE_FOOT_RAW",
     {255, 140, 0},
     true,
     "foot-referenced, raw leap-frog (Eq. 1-2)",
     nullptr,
     false,
     kMocapIn},
    {Method::kFoot,
     "foot",
     "CART_POSE_FOOT",
     {40, 160, 40},
     true,
     "foot-referenced with the speed Kalman filter (Eq. 1-2)",
     makeFootMethod,
     false,
     kMocapIn},
    {Method::kFootSmoothed,
     "foot_smoothed",
     "CART_POSE_FOOT_SMOOTHED",
     {0, 110, 70},
     true,
     "foot-referenced, the speed filter smoothed over the whole recording (RTS, offline)",
     nullptr,
     true,
     kMocapIn},
    {Method::kOdom,
     "odom",
     "CART_POSE_ODOM",
     {220, 40, 40},
     false,
     "wheel odometry (Eq. 3-4)",
     makeOdomMethod,
     false,
     kEncodersIn},
    {Method::kGyro,
     "gyro",
     "CART_POSE_GYRO",
     {20, 90, 200},
     false,
     "gyro-enhanced odometry (Eq. 5)",
     makeGyroMethod,
     false,
     Stream::kEncoders | Stream::kGyro,
     true},
    {Method::kFused,
     "fused",
     "CART_POSE_FUSED",
     {140, 60, 200},
     false,
     "fused Kalman filter: gyro + encoders + foot speed, ZUPT bias updates at every stop",
     makeFusedMethod,
     false,
     kAllInputs},
    {Method::kFusedSmoothed,
     "fused_smoothed",
     "CART_POSE_FUSED_SMOOTHED",
     {230, 100, 170},
     false,
     "fused, Rauch-Tung-Striebel smoothed over the whole session (offline)",
     nullptr,
     true,
     kAllInputs},
    {Method::kGyroClosed,
     "gyro_closed",
     "CART_POSE_GYRO_CLOSED",
     {90, 190, 240},
     false,
     "gyro, a closed path's end constraint spread over it by its error model (offline)",
     nullptr,
     true,
     Stream::kEncoders | Stream::kGyro},
    {Method::kFusedClosed,
     "fused_closed",
     "CART_POSE_FUSED_CLOSED",
     {240, 160, 30},
     false,
     "fused, smoothed with a closed path's end constraint (offline)",
     nullptr,
     true,
     kAllInputs},
};

/// Every method: the built-in ones, then any added with addMethod, in that order.
const std::list<MethodInfo>& methods();
/// The row of a method, nullptr if unknown.
const MethodInfo* methodInfo(Method m);
const MethodInfo* methodByName(std::string_view name);
const MethodInfo* methodByChannel(std::string_view channel);
/// The row whose poses place the shake removal's references (MethodInfo::shake_reference), nullptr if none.
const MethodInfo* shakeReference();
/// The method's name, "unknown" if it is not registered.
const char* methodName(Method m);
/// Changes whenever methods are added or removed (for tables derived from the registry).
int registryGeneration();

/// Adds a method at run time (a plug-in or a test), before any thread uses the registry; its strings must outlive
/// the registration (string literals). Throws std::invalid_argument if its id, name or channel is taken. Rows are
/// never moved: a pointer from methodInfo() stays valid until that row is removed.
void addMethod(const MethodInfo& m);
/// Removes a method added with addMethod.
void removeMethod(Method m);
/// A method added for the lifetime of this object (tests).
class ScopedMethod {
 public:
  explicit ScopedMethod(const MethodInfo& m) : id_(m.id) { addMethod(m); }
  ~ScopedMethod() { removeMethod(id_); }
  ScopedMethod(const ScopedMethod&) = delete;
  ScopedMethod& operator=(const ScopedMethod&) = delete;

 private:
  Method id_;
};

}  // namespace mocart
