#include "mocart/reporting/report.hpp"

#include "mocart/reporting/format.hpp"
#include "mocart/reporting/real_data_report.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace mocart::eval {

namespace {

using reporting::fixed;

const GroupStats* findGroup(const std::vector<GroupStats>& gs, const std::string& name) {
  for (const auto& g : gs) {
    if (g.group == name) return &g;
  }
  return nullptr;
}

/// The statistic a paper figure is compared with.
const Stats* ours(const std::vector<GroupStats>& gs, const PaperFigure& f) {
  const GroupStats* g = findGroup(gs, f.group);
  if (!g) return nullptr;
  const std::map<Method, Stats>* m = f.group == "straight" ? &g->abs_forward_pct
                                     : f.unit == "deg"     ? &g->heading_deg
                                                           : &g->return_pct;
  auto it = m->find(f.method);
  return it == m->end() ? nullptr : &it->second;
}

std::string sessionRows(const std::vector<SessionResult>& rs) {
  std::ostringstream os;
  os << "| log | scenario | seed | method | forward err % (Eq. 6) | return err % (Eq. 7) | heading err deg (Eq. 8) | "
        "end error x, y (m) | RMS position err (m) | end-point err (m) |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rs) {
    for (const auto& m : r.methods) {
      // Skip methods with nothing to report (the foot methods on closed paths: straight paths only).
      if (!m.valid ||
          !(std::isfinite(m.forward_err_pct) || std::isfinite(m.return_err_pct) || std::isfinite(m.rms_position_err_m)))
        continue;
      const std::string log = r.log_path.substr(r.log_path.find_last_of('/') + 1);
      os << "| " << log << " | " << r.scenario << " | " << r.seed << " | " << methodName(m.method) << " | "
         << fixed(m.forward_err_pct) << " | " << fixed(m.return_err_pct) << " | " << fixed(m.heading_err_deg) << " | "
         << (m.end_err_m.allFinite() ? fixed(m.end_err_m.x(), 3) + ", " + fixed(m.end_err_m.y(), 3) : "-") << " | "
         << fixed(m.rms_position_err_m, 3) << " | " << fixed(m.end_point_err_m, 3) << " |\n";
    }
  }
  return os.str();
}

/// Per method whose poses carry a covariance: the mean over the sessions of each consistency figure (pairs: the
/// number of sessions).
std::map<Method, Consistency> meanConsistency(const std::vector<SessionResult>& rs) {
  struct Acc {
    std::vector<double> inside, sigma, nees, inside_ref, sd_t;
  };
  std::map<Method, Acc> by;
  for (const SessionResult& r : rs) {
    for (const MethodResult& m : r.methods) {
      const Consistency& c = m.consistency;
      if (!m.valid || c.pairs == 0) continue;
      Acc& a = by[m.method];
      a.inside.push_back(c.inside_2sigma);
      a.sigma.push_back(c.median_sigma);
      a.inside_ref.push_back(c.inside_2sigma_ref);
      a.sd_t.push_back(c.reference_timing_sd_s);
      if (std::isfinite(c.nees_per_dim)) a.nees.push_back(c.nees_per_dim);
    }
  }
  std::map<Method, Consistency> out;
  for (const auto& [m, a] : by) {
    Consistency& c = out[m];
    c.pairs = static_cast<int64_t>(a.inside.size());
    c.inside_2sigma = stats(a.inside).mean;
    c.median_sigma = stats(a.sigma).mean;
    c.nees_per_dim = a.nees.empty() ? kNaN : stats(a.nees).mean;
    c.inside_2sigma_ref = stats(a.inside_ref).mean;
    c.reference_timing_sd_s = stats(a.sd_t).mean;
  }
  return out;
}

nlohmann::json consistencyJson(const Consistency& c) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"n", c.pairs},
          {"inside_2sigma", num(c.inside_2sigma)},
          {"median_sigma", num(c.median_sigma)},
          {"nees_per_dim", num(c.nees_per_dim)},
          {"reference_timing_sd_s", num(c.reference_timing_sd_s)},
          {"inside_2sigma_with_reference_timing", num(c.inside_2sigma_ref)}};
}

nlohmann::json statsJson(const Stats& s) {
  return {{"n", s.n}, {"mean", s.mean}, {"sd", s.sd}, {"min", s.min}, {"max", s.max}};
}

nlohmann::json sessionsJson(const std::vector<SessionResult>& rs) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : rs) {
    nlohmann::json j{{"log", r.log_path},        {"scenario", r.scenario},   {"seed", r.seed}, {"kind", r.kind},
                     {"direction", r.direction}, {"has_truth", r.has_truth}, {"note", r.note}};
    j["truth_has_heading"] = r.truth_has_heading;
    j["true_length_m"] = std::isfinite(r.true_length_m) ? nlohmann::json(r.true_length_m) : nlohmann::json();
    for (const auto& m : r.methods) {
      auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
      j["methods"][methodName(m.method)] = {{"valid", m.valid},
                                            {"forward_err_pct", num(m.forward_err_pct)},
                                            {"return_err_pct", num(m.return_err_pct)},
                                            {"heading_err_deg", num(m.heading_err_deg)},
                                            {"distance_err_pct", num(m.distance_err_pct)},
                                            {"end_err_x_m", num(m.end_err_m.x())},
                                            {"end_err_y_m", num(m.end_err_m.y())},
                                            {"end_distance_m", num(m.end_distance_m)},
                                            {"rms_position_err_m", num(m.rms_position_err_m)},
                                            {"end_point_err_m", num(m.end_point_err_m)},
                                            {"aligned_pairs", m.aligned_pairs},
                                            {"rotation_deg", num(m.rotation_deg)}};
      if (m.consistency.pairs > 0) j["methods"][methodName(m.method)]["consistency"] = consistencyJson(m.consistency);
    }
    a.push_back(j);
  }
  return a;
}

}  // namespace

std::string paperTable(const std::vector<GroupStats>& groups) {
  std::ostringstream os;
  char line[256];
  std::snprintf(line, sizeof line, "%-58s %-9s %-16s %-22s\n", "metric", "method", "paper mean (sd)",
                "mocart mean (sd) [n]");
  os << line;
  for (const auto& f : paperFigures()) {
    const Stats* s = ours(groups, f);
    const std::string paper = fixed(f.mean, 1) + (std::isfinite(f.sd) ? " (" + fixed(f.sd) + ")" : "") + " " + f.unit;
    const std::string mine =
        s ? fixed(s->mean) + " (" + fixed(s->sd) + ") " + f.unit + " [" + std::to_string(s->n) + "]" : "-";
    std::snprintf(line, sizeof line, "%-58s %-9s %-16s %-22s\n", f.metric.c_str(), methodName(f.method), paper.c_str(),
                  mine.c_str());
    os << line;
  }
  // The same metrics for every registered method the paper does not have (fused, smoothed ones...).
  std::vector<PaperFigure> beyond;
  for (const PaperFigure& f : paperFigures()) {
    if (!beyond.empty() && beyond.back().metric == f.metric) continue;
    beyond.push_back(f);
  }
  for (const MethodInfo& info : methods()) {
    bool in_paper = false;
    for (const PaperFigure& f : paperFigures()) in_paper = in_paper || f.method == info.id;
    if (in_paper) continue;
    for (PaperFigure f : beyond) {
      f.method = info.id;
      const Stats* s = ours(groups, f);
      if (!s || s->n == 0) continue;
      const std::string mine = fixed(s->mean) + " (" + fixed(s->sd) + ") " + f.unit + " [" + std::to_string(s->n) + "]";
      std::snprintf(line, sizeof line, "%-58s %-9s %-16s %-22s\n", f.metric.c_str(), info.name, "-", mine.c_str());
      os << line;
    }
  }
  return os.str();
}

std::string calibratedTable(const std::vector<GroupStats>& nominal, const std::vector<GroupStats>& calibrated) {
  std::ostringstream os;
  char line[320];
  std::snprintf(line, sizeof line, "%-58s %-9s %-16s %-22s %-22s\n", "metric", "method", "paper mean (sd)",
                "nominal mean (sd) [n]", "calibrated mean (sd) [n]");
  os << line;
  for (const auto& f : paperFigures()) {
    auto cell = [&](const Stats* s) {
      return s ? fixed(s->mean) + " (" + fixed(s->sd) + ") " + f.unit + " [" + std::to_string(s->n) + "]"
               : std::string("-");
    };
    const std::string paper = fixed(f.mean, 1) + (std::isfinite(f.sd) ? " (" + fixed(f.sd) + ")" : "") + " " + f.unit;
    std::snprintf(line, sizeof line, "%-58s %-9s %-16s %-22s %-22s\n", f.metric.c_str(), methodName(f.method),
                  paper.c_str(), cell(ours(nominal, f)).c_str(), cell(ours(calibrated, f)).c_str());
    os << line;
  }
  return os.str();
}

namespace {

/// One target's row: the statistic it is judged on (nominal or calibrated sessions) and whether its mean is within.
struct TargetRow {
  const Target* t;
  const Stats* s;
  std::string data, mine, verdict;
};

/// A figure of the report: the image with its caption below (mocart-eval's runner captions every plot and indexes
/// every figure of the folder afterwards: mocart/reporting/report_figures.hpp).
std::string figureMarkdown(const ReportInput& in, const std::string& file) {
  auto it = in.captions.find(file);
  const std::string c = it != in.captions.end() ? it->second : file;
  return "![" + c + "](" + file + ")\n\n*" + c + "*\n\n";
}

std::vector<TargetRow> targetRows(const std::vector<GroupStats>& nominal, const std::vector<GroupStats>& calibrated) {
  std::vector<TargetRow> rows;
  for (const Target& t : targets()) {
    TargetRow r{&t, ours(t.calibrated ? calibrated : nominal, t.figure), t.calibrated ? "calibrated" : "nominal", "-",
                "not measured"};
    if (r.s && r.s->n > 0) {
      r.mine = fixed(r.s->mean) + " (" + fixed(r.s->sd) + ") " + t.figure.unit + " [" + std::to_string(r.s->n) + "]";
      r.verdict = r.s->mean <= t.figure.mean ? "met" : "NOT met";
    }
    rows.push_back(r);
  }
  return rows;
}

}  // namespace

std::string targetsTable(const std::vector<GroupStats>& nominal, const std::vector<GroupStats>& calibrated) {
  std::ostringstream os;
  char line[320];
  std::snprintf(line, sizeof line, "%-58s %-14s %-11s %-10s %-24s %s\n", "beyond the paper: metric", "method",
                "parameters", "target", "mocart mean (sd) [n]", "verdict");
  os << line;
  for (const TargetRow& r : targetRows(nominal, calibrated)) {
    const PaperFigure& f = r.t->figure;
    std::snprintf(line, sizeof line, "%-58s %-14s %-11s <= %-7s %-24s %s\n", f.metric.c_str(), methodName(f.method),
                  r.data.c_str(), (fixed(f.mean) + " " + f.unit).c_str(), r.mine.c_str(), r.verdict.c_str());
    os << line;
  }
  return os.str();
}

std::string consistencyTable(const std::vector<SessionResult>& rs, const std::string& parameters, bool as_markdown) {
  std::ostringstream os;
  for (const auto& [m, c] : meanConsistency(rs)) {
    const double inside = 100.0 * c.inside_2sigma;
    if (as_markdown) {
      os << "| " << parameters << " | " << methodName(m) << " | " << c.pairs << " | " << fixed(inside, 1) << " % | "
         << fixed(c.median_sigma) << " | " << fixed(c.nees_per_dim) << " | " << fixed(c.reference_timing_sd_s, 3)
         << " s: " << fixed(100.0 * c.inside_2sigma_ref, 1) << " % |\n";
    } else {
      char b[260];
      std::snprintf(b, sizeof b,
                    "  %-10s %-14s inside 2 sigma %5.1f %% of the path, median %.2f sigma, NEES/3 %s; with the "
                    "reference's timing (%.3f s) %5.1f %% [%lld]\n",
                    parameters.c_str(), methodName(m), inside, c.median_sigma, fixed(c.nees_per_dim).c_str(),
                    c.reference_timing_sd_s, 100.0 * c.inside_2sigma_ref, static_cast<long long>(c.pairs));
      os << b;
    }
  }
  return os.str();
}

namespace {
using Groups = std::vector<GroupStats>;

/// "mean (s.d.) unit" of a figure of ours, "-" without one.
std::string oursCell(const Stats* s, const PaperFigure& f) {
  return s ? fixed(s->mean) + " (" + fixed(s->sd) + ") " + f.unit : "-";
}

/// The paper's "mean (s.d.) unit".
std::string paperCell(const PaperFigure& f) {
  return fixed(f.mean, 1) + (std::isfinite(f.sd) ? " (" + fixed(f.sd) + ")" : "") + " " + f.unit;
}

void paperSection(std::ostream& os, const ReportInput& in, const Groups& groups) {
  os << "## The paper's figures against mocart's\n\n"
     << "Paper: Ojeda, Rebula, Adamczyk, Kuo, J Biomech 2013. mocart: the same methods on the paper's protocol in "
        "simulation ("
     << in.protocol.size() << " sessions), processed by `mocart-offline`.\n\n"
     << "| metric | method | paper mean (s.d.) | mocart mean (s.d.) | n |\n|---|---|---|---|---|\n";
  for (const auto& f : paperFigures()) {
    const Stats* s = ours(groups, f);
    os << "| " << f.metric << " | " << methodName(f.method) << " | " << paperCell(f) << " | " << oursCell(s, f) << " | "
       << (s ? s->n : 0) << " |\n";
  }
  os << "\nForward errors are absolute values (mean of |Eq. 6|); heading errors are absolute.\n\n";
}

void calibratedSection(std::ostream& os, const ReportInput& in, const Groups& groups) {
  const auto cal = aggregate(in.calibrated);
  os << "## After calibration\n\n"
     << "The same " << in.calibrated.size() << " sessions through `mocart-offline` with the session file that "
     << "`mocart-calibrate` wrote from other sessions (other seeds: never the evaluated ones). " << in.calibration
     << "\n\n"
     << "| metric | method | paper mean (s.d.) | nominal mean (s.d.) | calibrated mean (s.d.) | n |\n"
     << "|---|---|---|---|---|---|\n";
  for (const auto& f : paperFigures()) {
    const Stats* s = ours(groups, f);
    const Stats* c = ours(cal, f);
    os << "| " << f.metric << " | " << methodName(f.method) << " | " << paperCell(f) << " | " << oursCell(s, f) << " | "
       << oursCell(c, f) << " | " << (c ? c->n : 0) << " |\n";
  }
  os << "\n";
}

void groupsSection(std::ostream& os, const Groups& groups) {
  os << "## Every method, by group\n\n"
     << "| group | sessions | method | abs forward err % | signed forward err % | return err % | heading err deg | "
        "distance err % |\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& g : groups) {
    for (const MethodInfo& info : methods()) {
      const Method m = info.id;
      auto cell = [&](const std::map<Method, Stats>& mp) {
        auto it = mp.find(m);
        return it == mp.end() || it->second.n == 0 ? std::string("-")
                                                   : fixed(it->second.mean) + " (" + fixed(it->second.sd) + ")";
      };
      os << "| " << g.group << " | " << g.sessions << " | " << methodName(m) << " | " << cell(g.abs_forward_pct)
         << " | " << cell(g.signed_forward_pct) << " | " << cell(g.return_pct) << " | " << cell(g.heading_deg) << " | "
         << cell(g.distance_pct) << " |\n";
    }
  }
  os << "\n";
}

void targetsSection(std::ostream& os, const ReportInput& in, const Groups& groups) {
  os << "## Beyond the paper: mocart's targets\n\nThe same protocol: the live filters and smoothers on the sessions "
        "as they are, the calibrated figures on the same sessions after `mocart-calibrate` on other seeds.\n\n"
     << "| metric | method | parameters | target | mocart mean (s.d.) [n] | verdict |\n|---|---|---|---|---|---|\n";
  for (const TargetRow& r : targetRows(groups, aggregate(in.calibrated))) {
    os << "| " << r.t->figure.metric << " | " << methodName(r.t->figure.method) << " | " << r.data
       << " | <= " << fixed(r.t->figure.mean) << " " << r.t->figure.unit << " | " << r.mine << " | " << r.verdict
       << " |\n";
  }
  os << "\n";
}

void consistencySection(std::ostream& os, const ReportInput& in) {
  const std::string rows = consistencyTable(in.protocol, "nominal", true) +
                           consistencyTable(in.calibrated, "calibrated", true) +
                           consistencyTable(in.live, "live session", true);
  if (rows.empty()) return;
  os << "## Consistency: does each covariance describe its own error?\n\n"
     << "For every method whose poses carry an (x, y, yaw) covariance, against ground truth along the whole path "
        "(evo's association): the fraction of poses whose position error lies inside the pose's 2-sigma ellipse "
        "(86.5 % for a consistent filter; far less is over-confident, 100 % with a small median is inflated past "
        "use), the median Mahalanobis distance, and the normalised estimation error squared of (x, y, yaw) over "
        "the state dimension (NEES / 3: 1 when consistent); last, the reference's own timing uncertainty (how far "
        "its stamps stray from a steady clock: 0 for the simulation's truth) and the 2-sigma test with it added "
        "along the reference's velocity. Mean over the sessions.\n\n"
     << "| parameters | method | sessions | inside 2 sigma | median (sigma) | NEES / 3 | reference timing s.d.: "
        "inside "
        "2 sigma with it |\n|---|---|---|---|---|---|---|\n"
     << rows << "\n";
}

/// The sections after the paper's and the targets: closed paths, gait, vibration, real data, plots, sessions, notes.
void closingSections(std::ostream& os, const ReportInput& in) {
  if (!in.closed_path_markdown.empty()) os << in.closed_path_markdown << "\n";
  if (!in.gait_markdown.empty()) os << in.gait_markdown << "\n";
  os << vibration::markdown(in.vibration);  // "" without stationary markers (vibration_report.hpp)
  if (!in.real_data.empty()) {
    os << "## Real data\n\nRecordings nobody here made, read from `" << in.real_data_dir
       << "` (../shared/data/MANIFEST.md says where each comes from); a dataset that is absent is a skipped line.\n\n"
       << realDataMarkdown(in.real_data);
  }
  if (!in.plots.empty()) {
    os << "## Plots\n\n";
    for (const auto& p : in.plots) os << figureMarkdown(in, p);
  }
  if (!in.protocol.empty()) os << "## Every protocol session\n\n" << sessionRows(in.protocol) << "\n";
  if (!in.notes.empty()) {
    os << "## Notes\n\n";
    for (const auto& n : in.notes) os << "- " << n << "\n";
  }
}
}  // namespace

void writeMarkdown(const ReportInput& in, const std::string& path) {
  std::ofstream os(path);
  if (!os) throw std::runtime_error("cannot write " + path);
  const auto groups = aggregate(in.protocol);
  os << "# " << in.title << "\n\n";
  if (!in.protocol.empty()) {
    paperSection(os, in, groups);
    if (!in.calibrated.empty()) calibratedSection(os, in, groups);
    groupsSection(os, groups);
  }
  if (!in.live.empty()) {
    os << "## Live session (drivers, estimator and mocart-record as separate processes on the bus)\n\n"
       << sessionRows(in.live) << "\n";
  }
  if (!in.protocol.empty()) {
    targetsSection(os, in, groups);
    consistencySection(os, in);
  }
  closingSections(os, in);
}

void writeJson(const ReportInput& in, const std::string& path) {
  nlohmann::json j;
  j["title"] = in.title;
  j["live_sessions"] = sessionsJson(in.live);
  j["protocol_sessions"] = sessionsJson(in.protocol);
  if (!in.closed_path_json.empty()) j["closed_paths"] = nlohmann::json::parse(in.closed_path_json);
  const auto groups = aggregate(in.protocol);
  const auto cal_groups = aggregate(in.calibrated);
  // Per group (straight, closed, closed_cw, closed_ccw): every figure per method, and the covariances' consistency.
  auto groupsJson = [](const std::vector<GroupStats>& gs, const std::vector<SessionResult>& rs) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& g : gs) {
      nlohmann::json gj{{"sessions", g.sessions}};
      auto put = [&](const char* key, const std::map<Method, Stats>& mp) {
        for (const auto& [m, s] : mp) gj["methods"][methodName(m)][key] = statsJson(s);
      };
      put("abs_forward_err_pct", g.abs_forward_pct);
      put("signed_forward_err_pct", g.signed_forward_pct);
      put("return_err_pct", g.return_pct);
      put("heading_err_deg", g.heading_deg);
      put("distance_err_pct", g.distance_pct);
      std::vector<SessionResult> members;
      for (const SessionResult& r : rs) {
        const auto in_groups = groupsOf(r);
        if (std::find(in_groups.begin(), in_groups.end(), g.group) != in_groups.end()) members.push_back(r);
      }
      for (const auto& [m, c] : meanConsistency(members))
        gj["methods"][methodName(m)]["consistency"] = consistencyJson(c);
      out[g.group] = gj;
    }
    return out;
  };
  j["groups"] = groupsJson(groups, in.protocol);
  if (!in.calibrated.empty()) j["calibrated_groups"] = groupsJson(cal_groups, in.calibrated);
  if (!in.calibrated.empty()) {
    j["calibrated_sessions"] = sessionsJson(in.calibrated);
    j["calibration"] = in.calibration;
  }
  j["paper_comparison"] = nlohmann::json::array();
  for (const auto& f : paperFigures()) {
    const Stats* s = ours(groups, f);
    const Stats* c = ours(cal_groups, f);
    j["paper_comparison"].push_back({{"metric", f.metric},
                                     {"group", f.group},
                                     {"method", methodName(f.method)},
                                     {"unit", f.unit},
                                     {"paper_mean", f.mean},
                                     {"paper_sd", std::isfinite(f.sd) ? nlohmann::json(f.sd) : nlohmann::json()},
                                     {"mocart_mean", s ? nlohmann::json(s->mean) : nlohmann::json()},
                                     {"mocart_sd", s ? nlohmann::json(s->sd) : nlohmann::json()},
                                     {"mocart_n", s ? s->n : 0},
                                     {"calibrated_mean", c ? nlohmann::json(c->mean) : nlohmann::json()},
                                     {"calibrated_sd", c ? nlohmann::json(c->sd) : nlohmann::json()},
                                     {"calibrated_n", c ? c->n : 0}});
  }
  j["targets"] = nlohmann::json::array();
  for (const TargetRow& r : targetRows(groups, cal_groups)) {
    j["targets"].push_back({{"metric", r.t->figure.metric},
                            {"method", methodName(r.t->figure.method)},
                            {"parameters", r.data},
                            {"unit", r.t->figure.unit},
                            {"target_max", r.t->figure.mean},
                            {"mocart_mean", r.s ? nlohmann::json(r.s->mean) : nlohmann::json()},
                            {"mocart_sd", r.s ? nlohmann::json(r.s->sd) : nlohmann::json()},
                            {"mocart_n", r.s ? r.s->n : 0},
                            {"met", r.s && r.s->n > 0 && r.s->mean <= r.t->figure.mean}});
  }
  if (!in.real_data.empty()) j["real_data"] = realDataJson(in.real_data);
  if (!vibration::json(in.vibration).empty()) j["vibration"] = vibration::json(in.vibration);
  j["notes"] = in.notes;
  std::ofstream os(path);
  if (!os) throw std::runtime_error("cannot write " + path);
  os << j.dump(2) << "\n";
}

}  // namespace mocart::eval
