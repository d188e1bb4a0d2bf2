// The one table of the session file's parameters: each key once, with its unit, its valid range, a line
// of documentation and where its value lives in SessionConfig. The loader (config.cpp) reads and validates by it,
// docs/config.md is generated from it (mocart-config --doc), and the session-file writers (mocart-calibrate,
// mocart-import) write keys by its names. Defaults are not in it: a key's default is what a default-constructed
// SessionConfig holds (the struct member initialisers in core).
#pragma once

#include "mocart/config.hpp"

#include <yaml-cpp/yaml.h>

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <variant>
#include <vector>

namespace mocart::config {

/// How a key's value is read and checked.
enum class Kind {
  kNumber,    ///< a finite number in [lo, hi] ((lo, hi] when lo_open)
  kInteger,   ///< a whole number in [lo, hi]
  kFlag,      ///< true or false
  kText,      ///< a string
  kChoice,    ///< one of choices
  kTextList,  ///< a list of strings (non-empty unless allow_empty)
  kNumList,   ///< a list of `length` numbers, each in [lo, hi]
  kMethod,    ///< a method name (core/registry.hpp), one that runs live
  kInputs,    ///< a non-empty list of input names (core/registry.hpp)
  kSurvey,    ///< the name of a survey CSV (label,x_m,y_m,z_m), relative to the session file; read into markers
};

/// Where a key's value lives in a SessionConfig.
using Accessor =
    std::variant<std::function<double&(SessionConfig&)>, std::function<int&(SessionConfig&)>,
                 std::function<int64_t&(SessionConfig&)>, std::function<bool&(SessionConfig&)>,
                 std::function<std::string&(SessionConfig&)>, std::function<std::vector<std::string>&(SessionConfig&)>,
                 std::function<std::array<double, 3>&(SessionConfig&)>, std::function<Method&(SessionConfig&)>,
                 std::function<std::array<bool, kNumStreams>&(SessionConfig&)>,
                 std::function<std::vector<FixedMarker>&(SessionConfig&)>>;

/// A check across keys, run right after the key is read: "" if the value is fine, else what was expected.
using Check = std::string (*)(const SessionConfig&);

struct Param {
  std::string key;  ///< dotted name: "cart.wheel_separation_m"
  Kind kind = Kind::kNumber;
  std::string unit;  ///< for the messages and the docs ("" for none; an integer's messages say "integer")
  double lo = 0, hi = 0;
  bool lo_open = false;              ///< kNumber: lo excluded
  std::vector<std::string> choices;  ///< kChoice
  size_t length = 0;                 ///< kNumList: the number of elements
  std::string element_names;         ///< kNumList: what they are, for the message ("roll, pitch, yaw")
  bool allow_empty = false;          ///< kTextList: [] allowed
  std::string doc;                   ///< what the key means (markdown, one paragraph)
  Accessor at;                       ///< where its value lives
  Check check = nullptr;             ///< a check across keys (the message names this key)
  std::string rule;                  ///< that check, for the docs' range column ("more than `view_min_x_m`")
  std::string doc_unit;              ///< the docs' unit when it differs from the messages' (integers: "messages")
};

/// A section of the file (a mapping): its heading and notes in docs/config.md.
struct SectionDoc {
  std::string path;   ///< dotted: "estimator.foot"
  std::string title;  ///< after the name in the heading ("" for none)
  std::string notes;  ///< paragraphs (markdown) before the section's keys
};

/// A key that has a new name (or section): session files written before the move still load. The loader reads the
/// old name's value into the new key with a warning, and stops at a file that gives both. Writers know only `to`.
struct MovedKey {
  std::string from;  ///< the old dotted name (not in the table)
  std::string to;    ///< the table's key it became
};

/// Every key, in the order the loader reads them (sections before their subsections).
const std::vector<Param>& params();
/// Every section, in the order of docs/config.md.
const std::vector<SectionDoc>& sections();
/// Every moved key, in the order of docs/config.md.
const std::vector<MovedKey>& movedKeys();
/// The key named so; nullptr if the table has none.
const Param* find(const std::string& key);

/// The shortest decimal text that reads back as exactly x ("0.2032", "4e-05").
std::string numberText(double x);
/// The value cfg holds for a key, as a YAML node (a scalar, or a flow-style list). Throws std::invalid_argument for
/// a name not in the table, and for a survey file (the file's name is not kept, only its markers).
YAML::Node valueOf(const SessionConfig& cfg, const std::string& key);
/// Sets a key of a session file's tree (making the sections it is in) to the value cfg holds (valueOf).
void setKey(YAML::Node& root, const std::string& key, const SessionConfig& cfg);
/// Sets a key of a session file's tree (making the sections it is in) to a value given as a node: for a survey
/// file's name, which SessionConfig does not keep. Throws std::invalid_argument for a name not in the table.
void setNode(YAML::Node& root, const std::string& key, const YAML::Node& value);
/// Sets every key of a section (and its subsections) to the values cfg holds.
void setSection(YAML::Node& root, const std::string& section, const SessionConfig& cfg);
/// Removes a dotted key from a session file's tree, if it is there (any name: an old one of movedKeys too).
void eraseKey(YAML::Node& root, const std::string& key);
/// A session file's text: the comment lines (without '#'), then the tree in block style.
std::string emit(const YAML::Node& root, const std::vector<std::string>& comments = {});

/// A range as the docs write it: "(0, 10]", "[0.5, 2]", "(0, 100000000]".
std::string rangeText(const Param& p);

}  // namespace mocart::config
