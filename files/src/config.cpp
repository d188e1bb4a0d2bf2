#include "mocart/config.hpp"

#include "mocart/config_table.hpp"

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <utility>

namespace mocart {

namespace {

/// One mapping of the file, with the keys read from it remembered so unknown keys can be reported.
class Section {
 public:
  Section(std::string file, YAML::Node node, std::string path)
      : file_(std::move(file)), node_(std::move(node)), path_(std::move(path)) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) fail(path_.empty() ? "(top level)" : path_, "expected a mapping");
  }

  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  [[noreturn]] void fail(const std::string& k, const std::string& what) const { throw ConfigError(file_, k, what); }

  /// The value of key k, or an undefined node (tests false) if the key or the whole section is absent.
  YAML::Node child(const std::string& k) {
    seen_.insert(k);
    if (!node_ || !node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& cn = node_;  // const access never inserts the key
    YAML::Node n = cn[k];
    if (n && n.IsNull()) return YAML::Node(YAML::NodeType::Undefined);  // "key:" with no value = not given
    return n;
  }

  Section sub(const std::string& k) { return Section(file_, child(k), key(k)); }

  /// A finite number in [lo, hi] (lo_open: in (lo, hi]); unit is for the message.
  void num(const std::string& k, double& v, double lo, double hi, const char* unit, bool lo_open = false) {
    YAML::Node n = child(k);
    if (!n) return;
    double x;
    try {
      x = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key(k), std::string("expected a number (") + unit + "), got " + describe(n));
    }
    if (!std::isfinite(x) || x < lo || x > hi || (lo_open && x <= lo)) {
      std::ostringstream os;
      os << "expected a number in " << (lo_open ? "(" : "[") << lo << ", " << hi << "] (" << unit << "), got "
         << n.Scalar();
      fail(key(k), os.str());
    }
    v = x;
  }
  void integer(const std::string& k, int& v, int lo, int hi) {
    double x = v;
    num(k, x, lo, hi, "integer");
    if (x != std::floor(x)) fail(key(k), "expected an integer, got " + child(k).Scalar());
    v = static_cast<int>(x);
  }
  void flag(const std::string& k, bool& v) {
    YAML::Node n = child(k);
    if (!n) return;
    try {
      v = n.as<bool>();
    } catch (const YAML::Exception&) {
      fail(key(k), "expected true or false, got " + describe(n));
    }
  }
  void text(const std::string& k, std::string& v) {
    YAML::Node n = child(k);
    if (!n) return;
    if (!n.IsScalar()) fail(key(k), "expected a string, got " + describe(n));
    v = n.as<std::string>();
  }
  void choice(const std::string& k, std::string& v, const std::vector<std::string>& allowed) {
    std::string s = v;
    text(k, s);
    for (const auto& a : allowed) {
      if (s == a) {
        v = s;
        return;
      }
    }
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    fail(key(k), "expected one of " + list + ", got '" + s + "'");
  }
  void textList(const std::string& k, std::vector<std::string>& v, bool allow_empty = false) {
    YAML::Node n = child(k);
    if (!n) return;
    if (!n.IsSequence() || (n.size() == 0 && !allow_empty)) {
      fail(key(k), allow_empty ? "expected a list of strings" : "expected a non-empty list of strings");
    }
    std::vector<std::string> out;
    for (const auto& e : n) {
      if (!e.IsScalar()) fail(key(k), "expected a list of strings");
      out.push_back(e.as<std::string>());
    }
    v = out;
  }
  /// A list of finite numbers, each in [lo, hi].
  void numList(const std::string& k, std::vector<double>& v, double lo, double hi, const char* unit) {
    YAML::Node n = child(k);
    if (!n) return;
    if (!n.IsSequence()) fail(key(k), std::string("expected a list of numbers (") + unit + "), got " + describe(n));
    std::vector<double> out;
    for (const auto& e : n) {
      double x = 0;
      try {
        x = e.as<double>();
      } catch (const YAML::Exception&) {
        fail(key(k), std::string("expected a list of numbers (") + unit + "), got " + describe(e) + " in it");
      }
      if (!std::isfinite(x) || x < lo || x > hi) {
        std::ostringstream os;
        os << "expected numbers in [" << lo << ", " << hi << "] (" << unit << "), got " << e.Scalar();
        fail(key(k), os.str());
      }
      out.push_back(x);
    }
    v = out;
  }
  /// A survey CSV named by key k (relative paths from the session file's folder); empty if the key is absent.
  std::vector<FixedMarker> surveyFile(const std::string& k) {
    std::string f;
    text(k, f);
    if (f.empty()) return {};
    std::string path = f;
    if (path[0] != '/') {
      const size_t slash = file_.find_last_of('/');
      if (slash != std::string::npos) path = file_.substr(0, slash + 1) + f;
    }
    std::ifstream in(path);
    if (!in) fail(key(k), "cannot open the survey file '" + path + "'");
    std::stringstream ss;
    ss << in.rdbuf();
    try {
      return parseSurvey(ss.str());
    } catch (const std::invalid_argument& e) {
      fail(key(k), path + ": " + e.what());
    }
  }
  /// Every key present must have been read.
  void finish() const {
    if (!node_ || !node_.IsMap()) return;
    for (const auto& kv : node_) {
      if (!kv.first.IsScalar()) {
        fail(path_.empty() ? "(top level)" : path_, "a key that is not a plain name (" + describe(kv.first) +
                                                        ") at line " + std::to_string(kv.first.Mark().line + 1));
      }
      const std::string k = kv.first.Scalar();
      if (!seen_.count(k)) fail(key(k), "unknown key (see docs/config.md for the keys of this section)");
    }
  }

 private:
  /// What a node is, for messages: 'text' for a scalar, else its kind and line.
  static std::string describe(const YAML::Node& n) {
    if (n.IsScalar()) return "'" + n.Scalar() + "'";
    const std::string at = " (line " + std::to_string(n.Mark().line + 1) + ")";
    if (n.IsSequence()) return "a list" + at;
    if (n.IsMap()) return "a mapping" + at;
    return "nothing";
  }
  std::string file_;
  YAML::Node node_;
  std::string path_;
  std::set<std::string> seen_;
};

/// The value of one table key read into cfg, validated as the table says.
void readParam(const config::Param& p, Section& s, const std::string& k, SessionConfig& cfg) {
  using config::Kind;
  const char* unit = p.unit.c_str();
  auto ref = [&](auto tag) -> auto& {
    using F = std::function<decltype(tag)&(SessionConfig&)>;
    return std::get<F>(p.at)(cfg);
  };
  switch (p.kind) {
    case Kind::kNumber: s.num(k, ref(double{}), p.lo, p.hi, unit, p.lo_open); break;
    case Kind::kInteger:
      if (std::holds_alternative<std::function<int64_t&(SessionConfig&)>>(p.at)) {
        int64_t& v = ref(int64_t{});
        int x = static_cast<int>(v);
        s.integer(k, x, static_cast<int>(p.lo), static_cast<int>(p.hi));
        v = x;
      } else {
        s.integer(k, ref(int{}), static_cast<int>(p.lo), static_cast<int>(p.hi));
      }
      break;
    case Kind::kFlag: s.flag(k, ref(bool{})); break;
    case Kind::kText: s.text(k, ref(std::string{})); break;
    case Kind::kChoice: s.choice(k, ref(std::string{}), p.choices); break;
    case Kind::kTextList: s.textList(k, ref(std::vector<std::string>{}), p.allow_empty); break;
    case Kind::kNumList: {
      std::array<double, 3>& a = ref(std::array<double, 3>{});
      std::vector<double> v(a.begin(), a.end());
      s.numList(k, v, p.lo, p.hi, unit);
      if (v.size() != p.length) s.fail(s.key(k), "expected three numbers [" + p.element_names + "] in " + p.unit);
      for (size_t i = 0; i < a.size(); ++i) a[i] = v[i];
      break;
    }
    case Kind::kMethod: {
      Method& method = ref(Method{});
      std::string m = methodName(method);
      s.text(k, m);
      const MethodInfo* info = methodByName(m);
      if (!info) {
        std::string known;
        for (const MethodInfo& mi : methods()) known += (known.empty() ? "" : ", ") + std::string(mi.name);
        s.fail(s.key(k), "expected one of " + known + "; got '" + m + "'");
      }
      if (info->offline_only) {
        s.fail(s.key(k), "'" + m + "' exists only at the end of a recorded session (mocart-offline), so it " +
                             "cannot place the live markers; choose a live method (mocart-offline places " +
                             "MARKERS_WORLD_SMOOTHED with the smoothed variant of this one)");
      }
      method = info->id;
      break;
    }
    case Kind::kInputs: {
      std::array<bool, kNumStreams>& expected = ref(std::array<bool, kNumStreams>{});
      std::vector<std::string> inputs;
      std::string known;
      for (const InputInfo& i : kInputs) {
        if (expected[static_cast<int>(i.stream)]) inputs.push_back(i.name);
        known += (known.empty() ? "" : ", ") + std::string(i.name);
      }
      s.textList(k, inputs);
      expected.fill(false);
      for (const auto& in : inputs) {
        const InputInfo* i = inputByName(in);
        if (!i) s.fail(s.key(k), "expected a list of " + known + "; got '" + in + "'");
        expected[static_cast<int>(i->stream)] = true;
      }
      break;
    }
    case Kind::kSurvey: ref(std::vector<FixedMarker>{}) = s.surveyFile(k); break;
  }
  if (p.check) {
    const std::string why = p.check(cfg);
    if (!why.empty()) s.fail(s.key(k), why);
  }
}

/// A dotted key's section ("" at the top level) and its name in it.
std::pair<std::string, std::string> splitKey(const std::string& key) {
  const size_t dot = key.rfind('.');
  if (dot == std::string::npos) return {"", key};
  return {key.substr(0, dot), key.substr(dot + 1)};
}

/// A key under its old name (config::movedKeys), read right after its new name: its value goes to the new key's
/// place, with a warning. Both names given is an error: which value was meant is not for the loader to guess.
void readMoved(const config::MovedKey& m, const config::Param& p, Section& now, Section& old, SessionConfig& cfg,
               const std::string& file) {
  const std::string old_name = splitKey(m.from).second;
  if (!old.child(old_name)) return;
  if (now.child(splitKey(m.to).second))
    old.fail(m.from, "expected only one of this key and '" + m.to + "' (its new name), got both");
  readParam(p, old, old_name, cfg);
  spdlog::warn("{}: key '{}' is now '{}': its value was read there; rename the key in the file", file, m.from, m.to);
}

/// The file's tree read by the table: every key in the table's order (a moved key's old name right after its new
/// one), each section checked for unknown keys right after its last key was read.
void readAll(const std::string& file, const YAML::Node& root, SessionConfig& cfg) {
  const auto& table = config::params();
  std::map<std::string, size_t> last;  // section -> the index of its last key (under it at any depth)
  auto lastIn = [&](const std::string& key, size_t i) {
    for (size_t dot = key.find('.'); dot != std::string::npos; dot = key.find('.', dot + 1)) {
      size_t& l = last[key.substr(0, dot)];
      l = std::max(l, i);
    }
  };
  std::map<std::string, std::vector<const config::MovedKey*>> moved;  // new key -> its old names
  for (const config::MovedKey& m : config::movedKeys()) moved[m.to].push_back(&m);
  for (size_t i = 0; i < table.size(); ++i) {
    lastIn(table[i].key, i);
    auto it = moved.find(table[i].key);
    if (it != moved.end()) {
      for (const config::MovedKey* m : it->second) lastIn(m->from, i);
    }
  }
  Section top(file, root, "");
  std::map<std::string, Section> open;
  // The section at a dotted path, opened (from its parent) on first use.
  std::function<Section&(const std::string&)> section = [&](const std::string& path) -> Section& {
    if (path.empty()) return top;
    auto it = open.find(path);
    if (it != open.end()) return it->second;
    const size_t dot = path.rfind('.');
    Section& parent = section(dot == std::string::npos ? "" : path.substr(0, dot));
    return open.emplace(path, parent.sub(dot == std::string::npos ? path : path.substr(dot + 1))).first->second;
  };
  auto finishAt = [&](std::string sec, size_t i) {  // the sections index i was the last key of, innermost first
    while (!sec.empty() && last.at(sec) == i) {
      section(sec).finish();
      sec = splitKey(sec).first;
    }
  };
  const std::vector<const config::MovedKey*> none;
  for (size_t i = 0; i < table.size(); ++i) {
    const config::Param& p = table[i];
    const auto [path, name] = splitKey(p.key);
    readParam(p, section(path), name, cfg);
    const auto it = moved.find(p.key);
    const std::vector<const config::MovedKey*>& olds = it == moved.end() ? none : it->second;
    for (const config::MovedKey* m : olds) readMoved(*m, p, section(path), section(splitKey(m->from).first), cfg, file);
    finishAt(path, i);
    for (const config::MovedKey* m : olds) finishAt(splitKey(m->from).first, i);
  }
  top.finish();
}

}  // namespace

SessionConfig loadSessionConfig(const std::string& path) {
  SessionConfig cfg;
  cfg.source_file = path;
  if (path.empty()) return cfg;
  YAML::Node root;
  {
    std::ifstream probe(path);
    if (!probe) throw ConfigError(path, "(file)", "cannot open the file");
  }
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    std::string where;
    if (!e.mark.is_null()) {
      where = " at line " + std::to_string(e.mark.line + 1) + ", column " + std::to_string(e.mark.column + 1);
    }
    throw ConfigError(path, "(file)", "not valid YAML" + where + ": " + e.msg);
  }
  readAll(path, root, cfg);
  return cfg;
}

sim::ScenarioConfig scenarioFor(const std::string& name, const SessionConfig& session,
                                const std::string& waypoints_file) {
  sim::ScenarioConfig named;
  try {
    named = sim::namedScenario(name);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("(command line)", "--sim", e.what());
  }
  sim::ScenarioConfig c = session.sim;
  c.name = named.name;
  c.path_kind = named.path_kind;
  c.clockwise = named.clockwise;
  c.straight_length_m = named.straight_length_m;
  c.motion.extra_targets_m = named.motion.extra_targets_m;
  if (sim::ScenarioConfig probe; sim::parseCalibrationScenario(name, probe)) {  // mocart-calibrate's scenarios
    if (probe.path_kind == "rectangle") c.rect_long_m = c.rect_short_m = probe.rect_long_m;
    if (probe.path_kind == "still") c.motion.still_start_s = probe.motion.still_start_s;
  }
  // A running scenario is a gait and a push speed: they replace the session's walking ones (docs/simulation.md).
  if (name.rfind("running_", 0) == 0) sim::runningGait(c);
  if (c.laps > 1 && (c.path_kind == "straight" || c.path_kind == "still")) {
    throw ConfigError(
        session.source_file.empty() ? "(defaults)" : session.source_file, "sim.laps",
        "expected 1 for scenario '" + name + "' (" + std::to_string(c.laps) +
            " laps need a closed path: rectangle_cw, rectangle_ccw, square_<L>m_cw/ccw or a closed file)");
  }
  if (c.path_kind == "file") {
    if (waypoints_file.empty()) throw ConfigError("(command line)", "--path-file", "scenario 'file' needs --path-file");
    std::ifstream in(waypoints_file);
    if (!in) throw ConfigError(waypoints_file, "(file)", "cannot open the path file");
    std::string line;
    int lineno = 0;
    while (std::getline(in, line)) {
      ++lineno;
      if (line.empty() || line[0] == '#') continue;
      for (char& ch : line)
        if (ch == ',') ch = ' ';
      std::istringstream is(line);
      double x, y;
      if (!(is >> x >> y)) {
        if (lineno == 1) continue;  // a header line
        throw ConfigError(waypoints_file, "line " + std::to_string(lineno), "expected 'x_m,y_m'");
      }
      c.waypoints.emplace_back(x, y);
    }
    if (c.waypoints.size() < 2) throw ConfigError(waypoints_file, "(file)", "expected at least two waypoints");
  }
  return c;
}

}  // namespace mocart
