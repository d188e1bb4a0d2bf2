// mocart-logdiff's logic: are the messages on the selected channels of two logs identical, byte for byte, in order?
// Or, by sequence number (mocart::messageSeq): is every message present in both identical, and how many does B
// lack (lost on the way to a recorder)?
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace mocart::tools::logdiff {

struct Options {
  std::string channels = ".*";  ///< compare only channels matching this regex
  bool by_seq = false;          ///< match messages by sequence number instead of position
  int64_t max_missing = 0;      ///< with by_seq: messages B may lack in all
};

/// Each channel's messages in log order.
using Messages = std::map<std::string, std::vector<std::vector<uint8_t>>>;

struct ChannelDiff {
  std::string channel;
  int64_t in_a = 0, in_b = 0;
  int64_t differ = 0;       ///< messages present in both that differ
  int64_t first_diff = -1;  ///< by position: index of the first difference (or the shorter count), -1 if equal
  int64_t missing = 0;      ///< by_seq: messages of A that B lacks
  int64_t only_in_b = 0;    ///< by_seq: messages of B whose sequence number A lacks
  std::vector<int64_t> differing_seqs;  ///< by_seq: the first three differing sequence numbers
  bool same() const { return differ == 0 && first_diff < 0 && missing == 0 && only_in_b == 0; }
};

struct Verdict {
  bool by_seq = false;
  std::vector<ChannelDiff> channels;
  int64_t compared = 0, differ = 0, missing = 0, only_in_b = 0;  ///< totals (compared: by_seq only)
  bool same = true;  ///< the logs agree (by_seq: at most max_missing missing from B, nothing else)
};

/// The messages of the channels matching channels_re (a regex, mocart::ConfigError if it is not one); the log's
/// damage report, if any, into damage. mocart::InputError if the log cannot be read.
Messages load(const std::string& path, const std::string& channels_re, std::string* damage = nullptr);
Verdict compare(const Messages& a, const Messages& b, const Options& opt);
/// compare(load(a), load(b)); damage is reported on stderr.
Verdict compareLogs(const std::string& a, const std::string& b, const Options& opt);
/// The verdict on stderr (spdlog), one line per channel and a total.
void report(const Verdict& v, const Options& opt);

}  // namespace mocart::tools::logdiff
