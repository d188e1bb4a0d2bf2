#include "mocart/tools/offline.hpp"
#include "mocart/tools/parallel.hpp"

#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/loop_closure.hpp"
#include "mocart/core/smoothed_markers.hpp"
#include "mocart/core/vibration.hpp"
#include "mocart/estimator_node.hpp"
#include "mocart/io/session_log.hpp"
#include "mocart/logio.hpp"

#include <spdlog/spdlog.h>
#include <mocart/log_source_t.hpp>
#include <mocart/session_info_t.hpp>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <utility>
#include <variant>

namespace mocart::tools::offline {

namespace {
/// Progress is reported every this many bytes read, not per event (a clock read and two std::function calls per
/// event were a few % of the run); the line itself is redrawn at most every 0.1 s anyway.
constexpr int64_t kProgressBytes = 1 << 20;
}  // namespace

const MethodInfo* smoothedVariant(Method m) {
  const MethodInfo* info = methodInfo(m);
  return info ? methodByName(std::string(info->name) + "_smoothed") : nullptr;
}

namespace {

/// Which of the log's mocap frames (those that decode, in log order, either form) to place: all, or the chain's.
struct FrameFilter {
  const std::vector<bool>* good = nullptr;
  int64_t skipped = 0;
  size_t next = 0;
  bool take() {
    const size_t k = next++;
    if (!good || (k < good->size() && (*good)[k])) return true;
    ++skipped;
    return false;
  }
};

/// The reading half of forEachPosedFrame: each posed frame, the pose found, to put(frame, pose) (which may take the
/// frame's contents: the reader's own frame is decoded into afresh each time); after each event, read(bytes read).
template <class Put, class Read>
int64_t readPosedFrames(const std::string& log_path, const std::vector<CartPose>& track, FrameFilter& filter, Put&& put,
                        Read&& read) {
  compact::MarkerChannel mocap(channels::kMocap);  // either form, frames in the order the estimator took them
  LogReader::Options only_mocap;                   // the other channels' payloads not even unpacked
  only_mocap.channels = [&](std::string_view ch) { return mocap.formOf(ch) != compact::MarkerChannel::Form::kNone; };
  LogReader reader(log_path, only_mocap);
  LogEventView ev;
  while (reader.next(ev)) {
    mocap.feedMocap(ev.channel, ev.data, ev.size, [&](StampedMocap& s) {
      if (!filter.take()) return;
      const auto pose = interpolatePose(track, s.sample.time_us);
      if (pose) put(s.sample, *pose);
    });
    read(reader.position());
  }
  return reader.position();
}

/// Every mocap frame of the log that the filter takes with the track's pose at its instant (frames outside the
/// track are left out), to fn(frame, pose), in log order; progress as offset + bytes read. Returns the bytes read.
/// With threads > 1 the log is read and decoded on a thread of its own (makeAhead), fn called on the caller's.
template <class Fn>
int64_t forEachPosedFrame(const std::string& log_path, const std::vector<CartPose>& track, int64_t offset,
                          const std::function<void(int64_t bytes_read)>& on_read, FrameFilter filter, int threads,
                          Fn&& fn, int64_t* skipped = nullptr) {
  int64_t next_report = 0;
  const auto report = [&](int64_t pos) {
    if (!on_read || pos < next_report) return;
    on_read(offset + pos);
    next_report = pos + kProgressBytes;
  };
  int64_t read = 0;
  if (threads <= 1) {
    read = readPosedFrames(
        log_path, track, filter, [&](MocapFrame& f, const CartPose& p) { fn(f, p); }, report);
  } else {
    // The frames move to the caller's thread and back, not copied: the reader's own frame is decoded into afresh.
    struct Posed {
      MocapFrame frame;
      CartPose pose;
      int64_t bytes_read = 0;
    };
    makeAhead<Posed>(
        [&](auto&& slot, auto&& between) {
          int64_t pos = 0;
          read = readPosedFrames(
              log_path, track, filter,
              [&](MocapFrame& f, const CartPose& p) {
                Posed& x = slot();
                std::swap(x.frame, f);
                x.pose = p;
                x.bytes_read = pos;
              },
              [&](int64_t at) { pos = at, between(); });
        },
        [&](Posed& x) {
          fn(x.frame, x.pose);
          report(x.bytes_read);
        });
  }
  if (skipped) *skipped = filter.skipped;
  return read;
}

/// The two-sided shake estimate of the posed frames that see a vibration reference (docs/vibration_removal.md).
struct Shake {
  std::vector<VibrationEstimate> estimates;  // one per posed frame with a reference in view, in log order
  std::vector<int64_t> ordinal;              // the posed frame's ordinal each belongs to
  int64_t bytes_read = 0;
};

Shake estimateShake(const std::string& log_path, const std::vector<CartPose>& track, const EstimatorConfig& cfg,
                    ReferenceMarkers& refs, const std::function<void(int64_t bytes_read)>& on_read,
                    const FrameFilter& filter, int threads) {
  Shake out;
  std::vector<VibrationFrame> frames;
  int64_t ordinal = 0;
  out.bytes_read =
      forEachPosedFrame(log_path, track, 0, on_read, filter, threads, [&](const MocapFrame& f, const CartPose& pose) {
        VibrationFrame v = sightReferences(f, pose, refs);
        if (!v.sightings.empty()) frames.push_back(std::move(v)), out.ordinal.push_back(ordinal);
        ++ordinal;
      });
  out.estimates = estimateVibrationTwoSided(frames, cfg.vibration, refs.size());
  return out;
}

}  // namespace

int64_t writeSmoothedMarkers(const std::string& log_path, const std::vector<CartPose>& finished,
                             const EstimatorConfig& cfg, LogWriter& writer, int64_t timestamp_us, std::string& note,
                             const std::function<void(int64_t bytes_read)>& on_read, int64_t* vibration_written,
                             const std::vector<bool>* mocap_good, int64_t* frames_skipped, int64_t* layouts_written,
                             int threads) {
  const MethodInfo* sm = smoothedVariant(cfg.markers_method);
  if (!sm) {
    note = std::string("the markers method ") + methodName(cfg.markers_method) + " has no smoothed variant";
    return 0;
  }
  std::vector<CartPose> track;
  for (const CartPose& p : finished) {
    if (p.method == sm->id) track.push_back(p);
  }
  std::stable_sort(track.begin(), track.end(),
                   [](const CartPose& a, const CartPose& b) { return a.time_us < b.time_us; });
  if (track.empty()) {
    note = std::string("no ") + sm->name + " poses";
    return 0;
  }
  // The second pass: every mocap frame again, placed with the smoothed pose at its instant. With vibration
  // references configured, a pass before it collects the references' world positions for the two-sided shake
  // estimate, which the placing pass removes from each frame.
  ReferenceMarkers refs(cfg.vibration, cfg.fiducials);
  FrameFilter filter;
  filter.good = mocap_good;
  Shake shake;
  if (refs.any()) shake = estimateShake(log_path, track, cfg, refs, on_read, filter, threads);
  int64_t seq = 0, vib_seq = 0, ordinal = 0, layout_seq = 0;
  size_t next = 0;
  WorldMarkers wm;  // one set of world markers and one buffer for the whole pass
  std::vector<uint8_t> bytes;
  compact::MarkerChannelWriter out(channels::kMarkersWorldSmoothed);  // _LAYOUT when due, then _POINTS
  forEachPosedFrame(
      log_path, track, shake.bytes_read, on_read, filter, threads,
      [&](MocapFrame& f, const CartPose& pose) {
        if (next < shake.estimates.size() && shake.ordinal[next] == ordinal) {
          VibrationEstimate& v = shake.estimates[next++];
          v.applied = v.valid && cfg.vibration.enabled;
          if (v.applied) removeVibration(f, v.offset_m);
          encodeInto(toLcm(v, vib_seq++), bytes);
          writer.write(timestamp_us, channels::kVibrationSmoothed, bytes);
        }
        ++ordinal;
        placeMarkers(f, pose, cfg.limits.max_marker_range_m, wm);
        out.writeWorld(wm, seq++, layout_seq, [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t) {
          writer.write(timestamp_us, ch, b);
        });
      },
      frames_skipped);
  if (vibration_written) *vibration_written = vib_seq;
  if (layouts_written) *layouts_written = out.layoutsSent();
  return seq;
}

std::optional<bool> sessionSaysClosed(const std::string& log_path) {
  constexpr int64_t kLookUs = 10'000'000;  // SESSION_INFO comes at the start and every second
  LogReader reader(log_path);
  LogEvent ev;
  int64_t first = INT64_MIN;
  while (reader.next(ev)) {
    if (first == INT64_MIN) first = ev.timestamp_us;
    if (ev.timestamp_us - first > kLookUs) break;
    if (ev.channel != channels::kSessionInfo) continue;
    if (auto m = decode<session_info_t>(ev.data.data(), ev.data.size())) return m->closed;
  }
  return std::nullopt;
}

std::vector<std::string> closedPathLines(const ClosedPathConfig& c, const NamedCounters& counters) {
  std::vector<std::string> out;
  for (const Method m : {Method::kGyroClosed, Method::kFusedClosed}) {
    const std::string name = methodName(m);
    const std::string base = name.substr(0, name.size() - 7);  // the method that makes it: gyro, fused
    const ClosedPathOutcome o = closedPathOutcomeFromCounters(base, counters);
    if (!o.finished) continue;
    const ClosedPathDecision d = decideClosedPath(c, o.end);
    std::string line = name + ": " + describeClosedPath(d, o.end, c);
    if (o.poses) line += "; " + describeHeading(o.heading) + " (" + std::to_string(o.poses) + " poses)";
    out.push_back(line);
  }
  return out;
}

namespace {

/// What each channel of the input is, looked up once per channel name (channels::find takes a lock and walks the
/// whole table), its counter, and for an estimator input its consistent chain (loginfo's: seq and stamps) and its
/// undecodable messages: a log has a handful of channels and millions of events.
enum class Kind { kReplaced, kSensor, kOther };
struct Seen {
  std::string name;
  Kind kind = Kind::kOther;
  int64_t n = 0;
  std::unique_ptr<io::StreamChain> chain;
  size_t chain_of = 0;  ///< the entry whose chain takes this channel's inputs (a mocap channel's: one for all forms)
  io::Tally undecodable;
};

/// One input event in the first pass: what the estimator's decoding half made of it (EstimatorNode::decode).
struct DecodedEvent {
  int64_t timestamp_us = 0;
  int64_t position = 0;  ///< the reader's, after the event (progress)
  std::string channel;
  bool ok = true;            ///< decoded, or not a sensor's
  Kind kind = Kind::kOther;  ///< its channel's (SeenChannels, counted when it was decoded)
  std::vector<EstimatorInput> inputs;
  std::vector<uint8_t> bytes;  ///< the event's, when the reader runs ahead and the output copies its input
};

class SeenChannels {
 public:
  explicit SeenChannels(bool keep_estimator_channels) : keep_(keep_estimator_channels) {}
  Seen& of(std::string_view ch) {
    if (last_ < seen_.size() && seen_[last_].name == ch) return seen_[last_];
    for (last_ = 0; last_ < seen_.size(); ++last_) {
      if (seen_[last_].name == ch) return seen_[last_];
    }
    Seen x;
    x.name = std::string(ch);
    x.kind = !keep_ && channels::isEstimatorChannel(ch) ? Kind::kReplaced
             : channels::isSensorChannel(ch)            ? Kind::kSensor
                                                        : Kind::kOther;
    x.chain_of = seen_.size();
    const InputInfo* in = x.kind == Kind::kSensor ? inputByChannel(ch) : nullptr;
    if (in && in->stream == Stream::kMocap) {
      // Every mocap frame, whatever its form (MOCAP, or MOCAP_POINTS and its layouts), in one chain: the first
      // frame channel's (a layout's frames are its points channel's), in the order the estimator took them.
      if (mocap_chain_ == kNone && ch != in->layout_channel) mocap_chain_ = seen_.size();
      if (mocap_chain_ != kNone) x.chain_of = mocap_chain_;
    }
    if (in && x.chain_of == seen_.size() && ch != (in->layout_channel ? in->layout_channel : "")) {
      x.chain = std::make_unique<io::StreamChain>(session_log::chainConfig(x.name, false));
    }
    seen_.push_back(std::move(x));
    last_ = seen_.size() - 1;
    return seen_.back();
  }
  /// The chain that takes c's inputs, nullptr if none (a layout heard before any mocap frame: its frames, held
  /// for it, go to the first frame channel's).
  io::StreamChain* chainOf(const Seen& c) {
    size_t i = c.chain_of;
    if (!seen_[i].chain && mocap_chain_ != kNone && inputByChannel(c.name) &&
        inputByChannel(c.name)->stream == Stream::kMocap)
      i = mocap_chain_;
    return seen_[i].chain.get();
  }
  /// The counts into s, every chain decided; returns the MOCAP chain's verdicts (of the MOCAP messages that
  /// decode, in log order).
  std::vector<bool> settle(Stats& s) {
    std::vector<bool> mocap_good;
    for (Seen& c : seen_) {
      if (c.kind == Kind::kReplaced) s.replaced[c.name] += c.n;
      if (c.kind == Kind::kOther) s.other[c.name] += c.n;
      if (c.undecodable.n) s.undecodable[c.name] = c.undecodable;
      if (!c.chain) continue;
      c.chain->finish();
      s.chains[c.name] = c.chain->stats();
      if (mocap_chain_ == kNone || &c != &seen_[mocap_chain_]) continue;
      mocap_good.resize(c.chain->size());
      for (size_t i = 0; i < mocap_good.size(); ++i) mocap_good[i] = c.chain->good(i);
    }
    return mocap_good;
  }

 private:
  static constexpr size_t kNone = static_cast<size_t>(-1);
  bool keep_;
  std::vector<Seen> seen_;
  size_t last_ = 0, mocap_chain_ = kNone;
};

/// LOG_SOURCE, the output's first event: the input's path from the output's folder, its size; its first event's time
/// (utime) is set when that is read.
log_source_t sourceOf(const LogReader& reader, const LogWriter& writer, const Options& opt) {
  namespace fs = std::filesystem;
  log_source_t m{};
  const fs::path in = fs::absolute(reader.path()).lexically_normal();
  const fs::path rel = in.lexically_relative(fs::absolute(writer.path()).parent_path().lexically_normal());
  m.path = rel.empty() ? in.string() : rel.string();
  m.bytes = std::max<int64_t>(reader.fileSize(), 0);
  m.replaced = !opt.keep_estimator_channels;
  m.writer = opt.writer;
  return m;
}

/// A piece of the first pass's output, handed in order to the thread that writes it (threads > 1): LOG_SOURCE with
/// the input's first time, an input event copied (--with-inputs), or one input event's estimator outputs.
struct OutputPiece {
  enum class What { kSource, kCopy, kOutputs } what = What::kOutputs;
  int64_t ts = 0;  ///< the input event's timestamp: the output events' (LOG_SOURCE's utime)
  std::string channel;
  std::vector<uint8_t> bytes;
  std::vector<EstimatorOutputs> outputs;
};

/// The first pass: every input event counted (seen), copied when asked, its sensor messages to the estimator (node,
/// whose outputs go with the time ts of the event that made them). total: the bytes all passes read (progress).
/// With threads, three stages in turn over the input, each on a thread of its own: reading and decoding, the
/// estimation, and the output's encoding and writing (the caller's); the output is the same bytes as on one thread.
class FirstPass {
 public:
  FirstPass(LogReader& reader, LogWriter& writer, EstimatorNode& node, const Options& opt, SeenChannels& seen, Stats& s,
            int64_t total)
      : reader_(reader),
        writer_(writer),
        node_(node),
        opt_(opt),
        seen_(seen),
        s_(s),
        total_(total),
        source_(sourceOf(reader, writer, opt)) {}

  void run(int64_t& ts) {
    if (opt_.threads <= 1) {
      oneThread(ts);
    } else {
      staged(ts);
    }
    if (first_ && !opt_.with_inputs) writeSource(0);  // an empty input
  }

 private:
  void oneThread(int64_t& ts) {
    DecodedEvent e;
    while (reader_.next(ev_)) {
      decodeInto(e);
      ts = e.timestamp_us;
      take(
          e, [&](int64_t first_us) { writeSource(first_us); },
          [&](DecodedEvent& x) { writer_.write(x.timestamp_us, x.channel, ev_.data, ev_.size); },
          [&](DecodedEvent& x) { node_.pushDecoded(x.inputs); });
    }
  }

  // Decoding a sensor message touches only the node's decoding half, the estimation only its estimator, the
  // output's encoding only its publishing half (EstimatorNode::estimateDecoded): the three run side by side.
  void staged(int64_t& ts) {
    using What = OutputPiece::What;
    int64_t last_ts = ts;
    makeAhead<OutputPiece>(
        [&](auto&& piece, auto&& between) {
          makeAhead<DecodedEvent>(
              [&](auto&& slot, auto&& handed) {
                while (reader_.next(ev_)) {
                  DecodedEvent& e = slot();
                  decodeInto(e);
                  if (opt_.with_inputs) e.bytes.assign(ev_.data, ev_.data + ev_.size);
                  handed();
                }
              },
              [&](DecodedEvent& e) {
                last_ts = e.timestamp_us;
                take(
                    e,
                    [&](int64_t first_us) {
                      OutputPiece& p = piece();
                      p.what = What::kSource, p.ts = first_us;
                    },
                    [&](DecodedEvent& x) {
                      OutputPiece& p = piece();
                      p.what = What::kCopy, p.ts = x.timestamp_us;
                      p.channel.assign(x.channel);
                      p.bytes.swap(x.bytes);  // the reader assigns the next event's bytes afresh
                    },
                    [&](DecodedEvent& x) {
                      OutputPiece* p = nullptr;
                      node_.estimateDecoded(x.inputs, [&](EstimatorOutputs&& out) {
                        if (!p) p = &piece(), p->what = What::kOutputs, p->ts = x.timestamp_us, p->outputs.clear();
                        p->outputs.push_back(std::move(out));
                      });
                    });
                between();
              });
        },
        [&](OutputPiece& p) {
          switch (p.what) {
            case What::kSource: writeSource(p.ts); break;
            case What::kCopy: writer_.write(p.ts, p.channel, p.bytes.data(), p.bytes.size()); break;
            case What::kOutputs:
              ts = p.ts;  // the publishing callback's time
              for (const EstimatorOutputs& out : p.outputs) node_.emit(out);
              p.outputs.clear();  // freed here, not on the estimation's thread when the piece is reused
              break;
          }
        });
    ts = last_ts;
  }

  /// One event of the input, its sensor message already decoded and counted (decodeInto): copied when asked (copy),
  /// its inputs to the estimator (estimate); LOG_SOURCE before the first event's outputs (source_at).
  template <class Source, class Copy, class Estimate>
  void take(DecodedEvent& e, Source&& source_at, Copy&& copy, Estimate&& estimate) {
    if (opt_.on_progress && e.position >= next_report_) {
      opt_.on_progress(e.position, total_);
      next_report_ = e.position + kProgressBytes;
    }
    if (first_) {
      s_.first_us = e.timestamp_us, first_ = false;
      if (!opt_.with_inputs) source_at(s_.first_us);  // before any output of this event
    }
    if (e.kind == Kind::kReplaced) return;
    if (opt_.with_inputs) copy(e);
    if (e.kind == Kind::kSensor) estimate(e);
  }

  /// The event counted by its channel, and its sensor message's inputs (or its failure to decode) in the channel's
  /// chain: on the decoding thread, in the events' order.
  void count(DecodedEvent& e) {
    Seen& c = seen_.of(e.channel);
    ++c.n;
    e.kind = c.kind;
    if (c.kind != Kind::kSensor) return;
    if (!e.ok) {
      ++s_.decode_errors;
      c.undecodable.add(e.timestamp_us);
    } else if (io::StreamChain* chain = seen_.chainOf(c)) {
      for (const EstimatorInput& in : e.inputs) {
        const auto [t, seq] = std::visit(
            [](const auto& x) {
              return std::pair<int64_t, int64_t>{x.time_us, x.seq};
            },
            in);
        chain->push(io::ChainItem{seq, t, e.timestamp_us, {}});
      }
    }
  }

  void decodeInto(DecodedEvent& e) {
    e.timestamp_us = ev_.timestamp_us;
    e.position = reader_.position();
    e.channel.assign(ev_.channel);
    e.inputs.clear();
    e.ok = node_.decode(e.channel, ev_.data, ev_.size, e.inputs);  // true, with no inputs, for any other channel
    count(e);
  }

  void writeSource(int64_t first_us) {
    source_.utime = first_us;
    writer_.write(first_us, channels::kLogSource, encode(source_));
  }

  LogReader& reader_;
  LogWriter& writer_;
  EstimatorNode& node_;
  const Options& opt_;
  SeenChannels& seen_;
  Stats& s_;
  const int64_t total_;
  log_source_t source_;
  LogEventView ev_;  // every input event is passed on from the reader's buffer, not copied out first
  int64_t next_report_ = 0;
  bool first_ = true;
};

}  // namespace

Stats run(LogReader& reader, LogWriter& writer, const EstimatorConfig& cfg_in, const Options& opt) {
  int64_t ts = 0;
  // What the session says about its path (closed_path.mode auto), read before the run: the methods decide in finish().
  EstimatorConfig cfg = cfg_in;
  if (opt.smooth && cfg.closed_path.mode == "auto" && !cfg.closed_path.session_closed)
    cfg.closed_path.session_closed = sessionSaysClosed(reader.path());
  EstimatorNode node(cfg,
                     [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t) { writer.write(ts, ch, b); });
  Stats s;
  const int64_t size = std::max<int64_t>(reader.fileSize(), 0);
  // With the smoother the input is read again (and once more for the two-sided shake estimate).
  const int64_t passes = opt.smooth ? (ReferenceMarkers(cfg.vibration, cfg.fiducials).any() ? 3 : 2) : 1;
  const int64_t total = passes * size;
  SeenChannels seen(opt.keep_estimator_channels);
  FirstPass(reader, writer, node, opt, seen, s, total).run(ts);
  const std::vector<bool> mocap_good = seen.settle(s);
  node.flush();
  if (opt.smooth) {
    const EstimatorOutputs fin =
        node.finish([&](size_t n, const std::function<void(size_t)>& piece) { forEachIndex(n, opt.threads, piece); });
    std::function<void(int64_t)> second;
    if (opt.on_progress) second = [&](int64_t b) { opt.on_progress(size + b, total); };
    s.smoothed_markers = writeSmoothedMarkers(reader.path(), fin.poses, cfg, writer, ts, s.smoothed_markers_skipped,
                                              second, &s.smoothed_vibration, &mocap_good, &s.smoothed_frames_skipped,
                                              &s.smoothed_layouts, opt.threads);
  }
  if (opt.on_progress) opt.on_progress(total, total);
  if (!writer.close()) throw std::runtime_error(writer.lastError());
  s.events = reader.stats().events;
  s.inputs_copied = opt.with_inputs;
  s.handled = node.handled();
  s.published = node.published() + s.smoothed_markers + s.smoothed_layouts + s.smoothed_vibration;
  s.counters = node.counters();
  if (opt.smooth) s.closed_path = closedPathLines(cfg.closed_path, s.counters);
  s.damage = reader.damageReport();
  return s;
}

void report(const Stats& s, const std::string& in, const std::string& out, double seconds) {
  spdlog::info("{} -> {}: {} events in {:.2f} s ({:.0f} events/s), {} sensor messages, {} outputs", in, out, s.events,
               seconds, static_cast<double>(s.events) / std::max(seconds, 1e-9), s.handled, s.published);
  if (!s.inputs_copied)
    spdlog::info("{}: the input is not copied ({} names it; --with-inputs copies it)", out, channels::kLogSource);
  for (const auto& [k, v] : s.replaced) spdlog::info("replaced {} earlier messages on {}", v, k);
  for (const auto& [k, v] : s.other) {
    spdlog::info("{} messages on {} (not an estimator input): {}", v, k,
                 s.inputs_copied ? "passed through" : "left in the input");
  }
  if (s.decode_errors) spdlog::warn("{} sensor messages could not be decoded and were skipped", s.decode_errors);
  for (const auto& [c, t] : s.undecodable) {
    spdlog::warn("input {}: {} messages that do not decode, skipped ({})", c, t.n, session_log::when(t, s.first_us));
  }
  for (const auto& [c, st] : s.chains) {
    const io::Tally j = st.junkAll();
    if (j.n == 0) continue;
    spdlog::warn(
        "input {}: {} messages with implausible seq/stamps (seq {}, stamp {}; {}): left to the estimator's input "
        "gate (its quarantined_ counter)",
        c, j.n, st.junk[static_cast<size_t>(io::Junk::kSeq)].n, st.junk[static_cast<size_t>(io::Junk::kStamp)].n,
        session_log::when(j, s.first_us));
  }
  if (s.smoothed_frames_skipped) {
    spdlog::warn("{}: {} mocap frames with implausible seq/stamps left out", channels::kMarkersWorldSmoothedPoints,
                 s.smoothed_frames_skipped);
  }
  std::string counters;
  for (const auto& [k, v] : s.counters) {
    if (v) counters += " " + k + "=" + std::to_string(v);
  }
  spdlog::info("estimator counters:{}", counters);
  if (!s.smoothed_markers_skipped.empty()) {
    spdlog::info("{} not written: {}", channels::kMarkersWorldSmoothedPoints, s.smoothed_markers_skipped);
  } else if (s.smoothed_markers) {
    spdlog::info("{}: {} frames placed with the smoothed poses", channels::kMarkersWorldSmoothedPoints,
                 s.smoothed_markers);
  }
  for (const auto& l : s.closed_path) spdlog::info("closed path, {}", l);
  if (s.smoothed_vibration) {
    spdlog::info("{}: {} frames with a vibration reference in view (two-sided estimate)", channels::kVibrationSmoothed,
                 s.smoothed_vibration);
  }
  if (!s.damage.empty()) spdlog::warn("input log damaged: {}", s.damage);
}

}  // namespace mocart::tools::offline
