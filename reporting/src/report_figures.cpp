#include "mocart/reporting/report_figures.hpp"

#include "mocart/process.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace mocart::tools::report_figures {

namespace {

constexpr const char* kBegin = "<!-- figures: the index of every figure (mocart-eval, report_figures) -->";
constexpr const char* kEnd = "<!-- /figures -->";

bool isPng(const std::string& target) {
  if (target.size() < 4) return false;
  std::string ext = target.substr(target.size() - 4);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png";
}

bool isRelative(const std::string& t) {
  return !t.empty() && t[0] != '/' && t.find("://") == std::string::npos && t.rfind("data:", 0) != 0;
}

/// The markdown without an earlier index block.
std::string withoutIndex(const std::string& md) {
  const size_t b = md.find(kBegin);
  if (b == std::string::npos) return md;
  const size_t e = md.find(kEnd, b);
  if (e == std::string::npos) return md;
  size_t after = e + std::string(kEnd).size();
  while (after < md.size() && md[after] == '\n') ++after;
  return md.substr(0, b) + md.substr(after);
}

std::string words(std::string s) {
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

/// "closed_cw_0" -> "closed, cw, #1"; "live_closed_cw_0" -> "live session, closed, cw, #1".
std::string plotKey(const std::string& key) {
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '_');) parts.push_back(p);
  std::string o;
  for (size_t i = 0; i < parts.size(); ++i) {
    std::string p = parts[i];
    const bool last_number = i + 1 == parts.size() && !p.empty() && std::all_of(p.begin(), p.end(), ::isdigit);
    if (last_number) p = "#" + std::to_string(std::stoi(p) + 1);
    if (p == "live") p = "live session";
    if (p == "cw") p = "clockwise";
    if (p == "ccw") p = "counter-clockwise";
    o += (o.empty() ? "" : ", ") + p;
  }
  return o;
}

std::string captionOr(const std::string& file, const std::string& linked,
                      const std::map<std::string, std::string>& captions) {
  auto it = captions.find(file);
  if (it != captions.end() && !it->second.empty()) return it->second;
  const std::string name = std::filesystem::path(file).filename().string();
  if (!linked.empty() && linked != file && linked != name) return linked;
  return captionFor(file);
}

}  // namespace

std::vector<Figure> linkedFigures(const std::string& md) {
  std::vector<Figure> out;
  for (size_t pos = md.find("]("); pos != std::string::npos; pos = md.find("](", pos + 2)) {
    const size_t close = md.find(')', pos + 2);
    if (close == std::string::npos) break;
    std::string target = md.substr(pos + 2, close - pos - 2);
    const size_t sp = target.find(' ');  // a link title: [x](file.png "title")
    if (sp != std::string::npos) target = target.substr(0, sp);
    if (target.rfind("./", 0) == 0) target = target.substr(2);
    if (!isPng(target) || !isRelative(target)) continue;
    // The caption: back to the matching '['.
    int depth = 0;
    size_t open = std::string::npos;
    for (size_t i = pos; i-- > 0;) {
      if (md[i] == '\n' && i + 1 < pos && md[i + 1] == '\n') break;  // not across paragraphs
      if (md[i] == ']') ++depth;
      if (md[i] == '[') {
        if (depth == 0) {
          open = i;
          break;
        }
        --depth;
      }
    }
    const std::string caption = open == std::string::npos ? "" : md.substr(open + 1, pos - open - 1);
    auto it = std::find_if(out.begin(), out.end(), [&](const Figure& f) { return f.file == target; });
    if (it == out.end()) {
      out.push_back({target, caption});
    } else if (it->caption.empty()) {
      it->caption = caption;
    }
  }
  return out;
}

std::string captionFor(const std::string& file) {
  const std::filesystem::path p(file);
  const std::string stem = p.stem().string();
  const std::string dir = p.parent_path().string();
  std::string c;
  auto starts = [&](const char* pre) { return stem.rfind(pre, 0) == 0; };
  if (stem == "return_errors") {
    c = "Return position errors of the closed loops, per method, with 2-sigma ellipses (the paper's figure)";
  } else if (stem == "allan_deviation") {
    c = "Allan deviation of the yaw gyro at standstill, with the fitted noise terms (mocart-calibrate)";
  } else if (starts("trajectory_")) {
    c = "Trajectories of every method against ground truth (" + plotKey(stem.substr(11)) + ")";
  } else if (starts("distance_error_")) {
    c = "Distance error of every method over time (" + plotKey(stem.substr(15)) + ")";
  } else {
    c = words(stem);
    if (!c.empty()) c[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(c[0])));
  }
  return dir.empty() ? c : c + " (" + dir + "/)";
}

std::string indexFigures(const std::string& markdown, const std::vector<std::string>& pngs,
                         const std::map<std::string, std::string>& captions) {
  std::string md = withoutIndex(markdown);
  std::vector<Figure> linked = linkedFigures(md);
  std::set<std::string> have;
  for (const auto& f : linked) have.insert(f.file);
  std::string extra;
  for (const auto& p : pngs) {
    if (have.count(p)) continue;
    const std::string c = captionOr(p, "", captions);
    extra += "![" + c + "](" + p + ")\n\n*" + c + "*\n\n";
    linked.push_back({p, c});
    have.insert(p);
  }
  if (!extra.empty()) {
    if (!md.empty() && md.back() != '\n') md += "\n";
    md += "\n## Other figures\n\nFigures in this folder that no section above shows.\n\n" + extra;
  }
  std::string index = std::string(kBegin) + "\n## Figures\n\n";
  if (linked.empty()) index += "No figures.\n";
  int n = 0;
  for (const auto& f : linked) {
    index += std::to_string(++n) + ". [" + captionOr(f.file, f.caption, captions) + "](" + f.file + ")\n";
  }
  index += std::string(kEnd) + "\n\n";
  // After the title line (and one blank line); at the top if there is no title.
  if (md.rfind("# ", 0) != 0) return index + md;
  const size_t nl = md.find('\n');
  const std::string title = nl == std::string::npos ? md + "\n" : md.substr(0, nl + 1);
  std::string rest = nl == std::string::npos ? "" : md.substr(nl + 1);
  rest.erase(0, rest.find_first_not_of('\n') == std::string::npos ? rest.size() : rest.find_first_not_of('\n'));
  return title + "\n" + index + rest;
}

std::vector<std::string> findPngs(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(dir, ec);
       !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    const std::string rel = std::filesystem::relative(it->path(), dir, ec).generic_string();
    if (isPng(rel)) out.push_back(rel);
  }
  std::sort(out.begin(), out.end());
  return out;
}

int indexReport(const std::string& dir, const std::map<std::string, std::string>& captions) {
  const std::string path = dir + "/report.md";
  std::ifstream in(path);
  if (!in) throw InputError("cannot read " + path + " (no report there: run mocart-eval --report " + dir + " first)");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string md = indexFigures(ss.str(), findPngs(dir), captions);
  std::ofstream out(path);
  out << md;
  if (!out.flush()) throw std::runtime_error("cannot write " + path);
  return static_cast<int>(linkedFigures(withoutIndex(md)).size());
}

}  // namespace mocart::tools::report_figures
