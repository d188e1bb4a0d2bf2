// The report links every figure: every PNG under a report folder is linked from its report.md (a relative link
// with a caption), and report.md starts with a "Figures" index. mocart-eval --report runs it after writing the report;
// `mocart-eval --index-figures DIR` runs it again after more was added to the folder (the main job's drill section).
// Text in, text out (indexFigures), so it does not depend on how the sections were written.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace mocart::tools::report_figures {

struct Figure {
  std::string file;     ///< relative to the report folder, '/'-separated
  std::string caption;  ///< the link's text ("" if it has none)
};

/// Every link or image to a .png in the markdown, in order of appearance, once per file (the first caption that is
/// not empty wins): `![caption](file.png)`, `[caption](file.png)`. Absolute paths and URLs are left out.
std::vector<Figure> linkedFigures(const std::string& markdown);

/// A caption for a figure nobody captioned, from its file name and mocart's naming
/// ("trajectory_closed_cw_0.png" -> "Trajectories of every method against ground truth: closed, cw, #1").
std::string captionFor(const std::string& file);

/// The markdown with (1) every PNG of pngs that it does not link appended in an "Other figures" section, as an
/// image with a caption (captions[file], else captionFor), and (2) a "Figures" index after the title (the first
/// "# " line) linking every figure with its caption. Idempotent: an earlier index (between the marker comments) is
/// replaced, and a figure linked once is not appended again.
std::string indexFigures(const std::string& markdown, const std::vector<std::string>& pngs,
                         const std::map<std::string, std::string>& captions = {});

/// Every *.png under dir (recursively), relative to dir, sorted.
std::vector<std::string> findPngs(const std::string& dir);

/// Reads dir/report.md, indexes it against findPngs(dir) and writes it back. Returns the number of figures indexed.
/// Throws mocart::InputError if report.md cannot be read, std::runtime_error if it cannot be written.
int indexReport(const std::string& dir, const std::map<std::string, std::string>& captions = {});

}  // namespace mocart::tools::report_figures
