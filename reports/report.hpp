#pragma once
// Markdown reports of studies, with plots drawn by gnuplot (Debian gnuplot-nox, svg terminal).
// Every plot's data and the gnuplot script that draws it are written beside report.md, and the
// report prints the commands that reproduce the study and the plots.
#include <optional>
#include <string>
#include <vector>

#include "registry.hpp"
#include "study.hpp"

namespace demcal {

struct StudyInfo {
  std::string kind;            // "replicate" or "cov-study"
  std::string command;         // the command line that reproduces the study
  std::string spec_path;
  std::string physics_id;
  std::string db_path;
  double threshold = 0.05;     // cov-study
  std::vector<std::string> quantities;  // cov-study: tracked for N_c
};

// Writes report.md, the plot data, plots.gp and the SVG plots into dir; returns the plot file
// names. Throws std::runtime_error when gnuplot fails or is missing.
std::vector<std::string> write_study_report(const std::string& dir, const StudyInfo& info,
                                            const std::vector<StoredRun>& runs, const Registry& registry);

// All of a study's tables and its report: runs.csv; stats.csv (replicate) or cov.csv and
// critical.json (cov-study); report.md with plots. Returns the overall critical N of a cov-study.
std::optional<long> write_study_outputs(const std::string& dir, const StudyInfo& info, const std::vector<StoredRun>& runs,
                                        const Registry& registry);

// study.toml: what `demcal report DIR` needs to rebuild a report from the database.
void write_study_file(const std::string& dir, const StudyInfo& info, const std::vector<StoredRun>& runs);
struct StudyFile {
  StudyInfo info;
  std::vector<std::string> run_keys;
};
StudyFile read_study_file(const std::string& dir);

}  // namespace demcal
