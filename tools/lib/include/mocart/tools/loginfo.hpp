// mocart-loginfo's logic: what logs hold (channels, counts, rates, fingerprints, sequence gaps, damage) and, for
// logs written by mocart-record, the recording's metadata, last status and closing summary; several logs are
// grouped into recordings (the files of one recorder session) and the messages lost between recordings are counted
// per channel from the sequence numbers (mocart::messageSeq). summarize() computes, render() writes the text.
#pragma once

#include <mocart/log_metadata_t.hpp>
#include <mocart/recorder_status_t.hpp>

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace mocart::tools::loginfo {

/// One channel over a file, a recording or everything.
struct Channel {
  int64_t events = 0, bytes = 0;
  int64_t first_us = 0, last_us = 0;      ///< receive times of its first and last event
  std::set<uint64_t> fingerprints;        ///< LCM type fingerprints seen (at most 4)
  int64_t first_seq = -1, last_seq = -1;  ///< -1: its type carries no sequence number
  int64_t first_seq_us = 0, last_seq_us = 0;
  int64_t seq_gaps = 0;  ///< messages missing between consecutive sequence numbers
  int64_t seq_back = 0;  ///< times the sequence number did not rise
};

struct File {
  std::string path;
  bool has_meta = false, has_status = false, has_summary = false;
  log_metadata_t meta;
  recorder_status_t status, summary;  ///< the last RECORDER_STATUS and the RECORDER_SUMMARY of this recorder
  int64_t events = 0, bytes = 0, first_us = INT64_MAX, last_us = INT64_MIN;
  int64_t own = 0;     ///< the recorder's own events (metadata, status, summary of its session)
  std::string damage;  ///< LogReader::damageReport()
  std::map<std::string, Channel> channels;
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

struct Report {
  std::vector<File> files;  ///< in recording order
  std::vector<Recording> recordings;
  std::map<std::string, Channel> channels;  ///< over everything
  int64_t events = 0, bytes = 0, first_us = INT64_MAX, last_us = INT64_MIN;
  int64_t unknown_events = 0;  ///< events on channels that are not mocart's (mocart::channels::isMocart)
  int64_t seq_gaps = 0;        ///< messages lost before the logs (inside recordings)
  int64_t lost_between = 0;    ///< messages lost between recordings
  std::vector<Between> between;
};

/// One log. Throws mocart::InputError if it cannot be read.
File readFile(const std::string& path);
/// The logs, in any order: mocart-record logs are ordered by session start and file index, others by first event.
Report summarize(const std::vector<std::string>& paths);
/// The text mocart-loginfo prints (docs/tools.md).
std::string render(const Report& r);

}  // namespace mocart::tools::loginfo
