// mocart-loginfo's logic: what logs hold (channels, counts, rates, fingerprints, sequence gaps, damage) and, for
// logs written by mocart-record, the recording's metadata, last status and closing summary; several logs are
// grouped into recordings (the files of one recorder session) and the messages lost between recordings are counted
// per channel from the sequence numbers (mocart::messageSeq). The logs given together are one session, in order:
// its verdicts are the losses (sequence gaps, a sequence going back, messages lost between recordings), the
// restarts (a STATUS_<NAME> channel whose pid changes or whose restarts counter rises), the silences (a channel
// that stops, or pauses much longer than its own typical interval, while the session's other data channels keep
// coming) and the crashes (a process whose last STATUS is not a clean stop and ends well before the log); and each
// process's clock offset from its STATUS, with a warning above Options::clock_warn_us. summarize() computes,
// render() writes the text, exitCode() is 1 when any verdict is bad (docs/tools.md, mocart-loginfo).
#pragma once

#include "mocart/io/stream_chain.hpp"

#include <mocart/log_metadata_t.hpp>
#include <mocart/log_source_t.hpp>
#include <mocart/recorder_status_t.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace mocart::tools::loginfo {

/// One channel over a file, a recording or everything. The sequence numbers are those of the channel's consistent
/// chain (io/stream_chain.hpp): a message whose seq or stamp does not fit its neighbours is junk, counted in
/// `implausible`, not a gap nor a seq going back; a message that fails the wire check of the channel's type is counted
/// in `undecodable`. Every count saturates.
struct Channel {
  int64_t events = 0, bytes = 0;
  int64_t first_us = 0, last_us = 0;  ///< receive times of its first and last event
  int64_t good = 0;                   ///< events that are the stream (all of them on a channel without seq)
  int64_t good_first_us = 0, good_last_us = 0;
  std::set<uint64_t> fingerprints;        ///< LCM type fingerprints seen (at most 4)
  int64_t first_seq = -1, last_seq = -1;  ///< -1: its type carries no sequence number
  int64_t first_seq_us = 0, last_seq_us = 0;
  io::ChainItem first_item, last_item;  ///< the chain's first and last message (seq, stamp, receive time)
  int64_t seq_gaps = 0;    ///< messages missing in the chain's gaps (each gap plausible for the time it spans)
  int64_t seq_back = 0;    ///< times the numbering started again lower (a restarted publisher)
  int64_t seq_jumps = 0;   ///< times it went on far ahead (more than the time allows: losses unknown)
  int64_t time_jumps = 0;  ///< times the stamps went on elsewhere while the numbering continued
  io::Tally implausible;   ///< messages with implausible seq/stamps: junk (receive times of the first and last)
  io::Tally undecodable;   ///< messages that fail the wire check of the channel's type
};

/// One STATUS message, as loginfo keeps it.
struct StatusSample {
  int64_t at_us = 0;  ///< receive time
  int32_t pid = 0;
  std::string process, host, state;
  int64_t restarts = -1;  ///< its restarts counter, -1 if it has none
  int64_t clock_offset_us = 0, clock_rtt_us = 0, clock_samples = 0, clock_pings = 0;
  int64_t started_utime = 0;  ///< 0 if it has none
  bool clock_reference = false;
};

struct File {
  std::string path;
  bool has_meta = false, has_status = false, has_summary = false;
  log_metadata_t meta;
  recorder_status_t status, summary;  ///< the last RECORDER_STATUS and the RECORDER_SUMMARY of this recorder
  int64_t events = 0, bytes = 0, first_us = INT64_MAX, last_us = INT64_MIN;
  int64_t own = 0;     ///< the recorder's own events (metadata, status, summary of its session)
  std::string damage;  ///< LogReader::damageReport()
  int64_t chunks = 0, chunked_events = 0, chunk_file_bytes = 0, chunk_plain_bytes = 0;  ///< LogReadStats' chunks
  std::string source;  ///< mocart-offline's output: the input its LOG_SOURCE names (as recorded), "" if none
  std::map<std::string, Channel> channels;
  /// receive time of every event of every mocart channel (of a numbered channel: of its chain's messages only)
  std::map<std::string, std::vector<int64_t>> times;
  /// STATUS messages per process: the channel STATUS_<NAME>, or for the legacy shared STATUS "STATUS process@host"
  std::map<std::string, std::vector<StatusSample>> statuses;
};

/// Consecutive files of one recorder session (or one log that is not mocart-record's).
struct Recording {
  std::vector<size_t> files;                ///< indices into Report::files, in file order
  std::map<std::string, Channel> channels;  ///< over its files; a gap between two files counts
  int64_t bus_events = 0, own_events = 0;
  int missing_file_index = -1;  ///< the first file index of the recording not among the logs given, -1 none
};

/// Messages of one channel published while no recorder wrote (between two recordings).
struct Loss {
  std::string channel;
  bool restarted = false;  ///< its numbering started again: the losses are unknown
  int64_t lost = 0, from_seq = 0, to_seq = 0, from_us = 0, to_us = 0;
};

struct Between {
  size_t before = 0, after = 0;  ///< indices into Report::recordings
  std::vector<Loss> losses;
};

/// A process that started again: its STATUS channel's pid changed (or its restarts counter rose).
struct Restart {
  std::string key, name;  ///< the STATUS key (File::statuses) and the process's name ("estimator")
  int64_t at_us = 0;      ///< the first STATUS of the new process
  int64_t down_us = 0;    ///< since the last STATUS of the old one
  int32_t pid_before = 0, pid_after = 0;
  int64_t restarts = -1;  ///< the new process's restarts counter (-1 none)
  /// The restart's gap in what the process publishes (the channel table's publisher): of its data channels' pauses
  /// between the old instance's last STATUS - kRestartGapBeforeUs and the new one's first STATUS +
  /// kRestartGapAfterUs, the one with the most messages missing at the channel's median interval (then the
  /// longest); empty if none is missing any.
  std::string gap_channel;
  int64_t gap_from_us = 0, gap_to_us = 0;
  int64_t gap_missing = 0;  ///< messages that channel would have sent meanwhile at its median interval
};
/// Where a restart's gap is looked for (STATUS is 1 Hz: the process died up to a second after its last one).
inline constexpr int64_t kRestartGapBeforeUs = 1000000;
inline constexpr int64_t kRestartGapAfterUs = 1000000;

/// Two processes publishing on one STATUS channel at the same time (not a fault: a naming problem).
struct Clash {
  std::string key, name;
  int32_t pid_a = 0, pid_b = 0;
};

/// A data channel that stopped while others kept coming.
struct Silence {
  std::string channel;
  int64_t from_us = 0, to_us = 0;  ///< its last event before the silence, its first after (the log's end if to_end)
  bool to_end = false;             ///< it never came back
  std::string other;               ///< the channel that kept coming the most meanwhile
  int64_t other_count = 0;         ///< its messages during the silence
  /// Messages it would have sent meanwhile at its median interval (to_us: the others' last message if to_end).
  int64_t missing = 0;
};

/// A process whose last STATUS is not a clean stop and that ends well before the log: it probably died.
struct Crash {
  std::string key, name, state;
  int64_t last_us = 0;
  int32_t pid = 0;
};

/// A process's clock offset to the reference (mocart-record's host), from its last STATUS that has one (or, if it
/// pinged and no answer ever came, its last STATUS with samples = 0).
struct ClockOffset {
  std::string key, name, process, host;
  int32_t pid = 0;
  bool reference = false;                          ///< this process is the reference
  int64_t offset_us = 0, rtt_us = 0, samples = 0;  ///< samples 0: it pinged and was never answered
  bool warn = false;                               ///< |offset| above Options::clock_warn_us
};

struct Options {
  int64_t clock_warn_us = 2000;  ///< a process whose clock is further than this from the reference's is warned about
  /// Called as the logs are read with the bytes read so far and the bytes of every log together: for a progress
  /// line on long logs (mocart/progress.hpp).
  std::function<void(int64_t done_bytes, int64_t total_bytes)> on_progress;
};

/// A channel pauses "much longer than its own typical interval" above max(kSilenceMinUs, kSilenceFactor x its
/// median interval).
inline constexpr int64_t kSilenceMinUs = 500000;
inline constexpr int64_t kSilenceFactor = 20;
/// The end of a normal session: drivers stop first, the estimator a moment later, the recorder last. A channel
/// that ends within this (beyond its silence threshold) of the others is not silent.
inline constexpr int64_t kEndToleranceUs = 1000000;
/// Another channel "kept coming" during a silence with at least this many messages (and half its own rate).
inline constexpr int64_t kKeptComingMin = 5;
/// A process's last STATUS (1 Hz) is "before the log's end" when more than this before it.
inline constexpr int64_t kStatusEndUs = 3000000;

struct Report {
  std::vector<File> files;  ///< in recording order
  std::vector<Recording> recordings;
  std::map<std::string, Channel> channels;  ///< over everything
  int64_t events = 0, bytes = 0, first_us = INT64_MAX, last_us = INT64_MIN;
  int64_t unknown_events = 0;  ///< events on channels that are not mocart's (mocart::channels::isMocart)
  int64_t seq_gaps = 0;        ///< messages lost before the logs (inside recordings)
  int64_t lost_between = 0;    ///< messages lost between recordings
  std::vector<Between> between;
  int64_t seq_back = 0;  ///< times a sequence number did not rise, over every channel (inside recordings)
  int64_t seq_jumps = 0, time_jumps = 0;  ///< new numberings far ahead, stamps that jumped (inside recordings)
  int64_t implausible = 0;                ///< junk: messages with implausible seq/stamps, every channel
  int64_t undecodable = 0;                ///< messages of mocart channels that fail their type's wire check
  int64_t restarted_between = 0;  ///< channels whose numbering started again between recordings (losses unknown)
  std::vector<Restart> restarts;
  std::vector<Silence> silences;
  std::vector<Crash> crashes;
  std::vector<Clash> clashes;
  std::vector<ClockOffset> clocks;
  Options options;
  /// Any loss, junk, restart, silence or crash.
  bool faulty() const {
    return seq_gaps > 0 || seq_back > 0 || seq_jumps > 0 || time_jumps > 0 || implausible > 0 || undecodable > 0 ||
           lost_between > 0 || restarted_between > 0 || !restarts.empty() || !silences.empty() || !crashes.empty();
  }
};

/// One log. Throws mocart::InputError if it cannot be read. on_read, if given, gets the bytes read so far.
File readFile(const std::string& path, const std::function<void(int64_t bytes_read)>& on_read = {});
/// The logs, in any order: mocart-record logs are ordered by session start and file index, others by first event.
Report summarize(const std::vector<std::string>& paths, const Options& o = {});
/// The text mocart-loginfo prints (docs/tools.md).
std::string render(const Report& r);
/// mocart-loginfo's exit code: 1 (kExitFailed) if r.faulty(), else 0.
int exitCode(const Report& r);

}  // namespace mocart::tools::loginfo
