// mocart-import's whole run: the input's kind decides the importer (import.hpp).
#include "mocart/io/import.hpp"
#include "mocart/io/marker_files.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"

#include <cctype>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace mocart::tools::import {

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
bool endsWith(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}
void writeFile(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f.flush()) throw std::runtime_error("cannot write the session file " + path);
}

std::string importBag(const FileImport& req) {
  BagOptions bag = req.bag;
  bag.scenario = req.lcm.scenario;
  const std::string dump = dumpBag(req.python, req.rosbag_dump, req.in, bag);
  std::istringstream lines(dump);
  LogWriter writer(req.out);
  const BagStats stats = importBagDump(lines, writer, bag, req.in);
  if (!req.session.empty()) writeFile(req.session, bagSessionYaml(bag, req.in));
  return bagReport(stats, bag);
}

std::string importMarkerFile(const FileImport& req, bool c3d) {
  MarkerImportOptions mk = req.markers;
  mk.scenario = req.lcm.scenario;
  drivers::MarkerFile f;
  try {
    f = c3d ? drivers::readC3d(req.in) : drivers::readTrc(req.in);
  } catch (const drivers::MarkerFileError& e) {
    throw InputError(e.what());
  }
  LogWriter writer(req.out);
  const MarkerImportStats stats = importMarkers(f, c3d ? "c3d" : "trc", writer, mk, req.in);
  if (!req.session.empty()) writeFile(req.session, markerSessionYaml(stats, req.in));
  const std::string notes = drivers::labelNotes(f);
  return markerReport(stats) + (notes.empty() ? "" : "  labels:" + notes.substr(1) + "\n");
}

std::string importRobotLog(const FileImport& req) {
  const Robot* robot = detectRobot(req.in);
  if (!robot) throw InputError(listUnknownLog(req.in) + "nothing imported");
  LogReader reader(req.in);
  LogWriter writer(req.out);
  const Stats stats = run(reader, writer, *robot, req.lcm);
  if (!req.session.empty()) writeFile(req.session, sessionYaml(*robot, req.in));
  return report(stats);
}

}  // namespace

std::string importFile(const FileImport& req) {
  std::ifstream probe(req.in, std::ios::binary);
  if (!probe) throw InputError(req.in + ": cannot open");
  const std::string ext = lower(req.in);
  if (isRosBag(req.in)) return importBag(req);
  if (endsWith(ext, ".c3d") || endsWith(ext, ".trc")) return importMarkerFile(req, endsWith(ext, ".c3d"));
  return importRobotLog(req);
}

}  // namespace mocart::tools::import
