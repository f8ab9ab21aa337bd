#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bayes_outputs.hpp"
#include "calibrate_bayes.hpp"
#include "prediction.hpp"
#include "run_outputs.hpp"

namespace fs = std::filesystem;

namespace demcal {

namespace {

std::vector<double> draws_of(const PosteriorDraws& d, size_t parameter) {
  std::vector<double> v;
  for (const auto& chain : d.chains)
    for (const auto& draw : chain) v.push_back(draw[parameter]);
  return v;
}

// posterior_samples.csv of every calibration, one after the other, chains renumbered 1, 2, ...
// Each calibration gives the same number of draws (the fewest any gives, picked evenly through
// its file), so that the mixture weighs the calibrations equally whatever their chains' lengths.
std::string pooled_samples_csv(const std::vector<std::string>& paths) {
  std::vector<std::vector<std::string>> rows(paths.size());
  std::string header;
  for (size_t k = 0; k < paths.size(); ++k) {
    std::ifstream in(paths[k]);
    std::string line;
    std::getline(in, header);
    while (std::getline(in, line)) rows[k].push_back(line);
  }
  size_t fewest = rows.front().size();
  for (const auto& r : rows) fewest = std::min(fewest, r.size());
  std::string out = header + "\n";
  long chain_offset = 0;
  for (const auto& r : rows) {
    long chains = 0, last = -1;
    for (size_t i = 0; i < fewest; ++i) {
      const std::string& line = r[(2 * i + 1) * r.size() / (2 * fewest)];
      const size_t comma = line.find(',');
      const long chain = std::stol(line.substr(0, comma));
      if (chain != last) ++chains, last = chain;
      out += std::to_string(chain_offset + chains) + line.substr(comma) + "\n";
    }
    chain_offset += chains;
  }
  return out;
}

}  // namespace

int calibrate_bayes_pooled(const CalibrationProblem& problem, Registry& registry, const BayesCommandOptions& c) {
  const fs::path dir(c.out_dir);
  std::vector<std::string> samples;
  std::vector<PosteriorDraws> draws;
  std::vector<std::vector<Verdict>> verdicts(c.pool);
  for (int k = 0; k < c.pool; ++k) {
    BayesCommandOptions one = c;
    one.pool = 1;
    one.first_seed = c.first_seed + kPoolSeedStride * static_cast<uint64_t>(k);
    one.out_dir = (dir / fmt::format("calibration_{}", k + 1)).string();
    fs::create_directories(one.out_dir);
    std::fprintf(stderr, "calibration %d of %d (first seed %llu): %s\n", k + 1, c.pool,
                 static_cast<unsigned long long>(one.first_seed), one.out_dir.c_str());
    if (const int status = calibrate_bayes(problem, registry, one, &verdicts[k]); status != 0) return status;
    samples.push_back((fs::path(one.out_dir) / "posterior_samples.csv").string());
    draws.push_back(read_posterior_samples(samples.back()));
  }

  write_text_atomically((dir / "posterior_samples.csv").string(), pooled_samples_csv(samples));
  const PosteriorDraws pooled = read_posterior_samples((dir / "posterior_samples.csv").string());
  std::string summary = "parameter,mean,sd,q05,q50,q95,calibrations,mean_single_width90,width90_over_single,identified_in\n";
  std::string table = "| parameter | pooled median [90 %] | pooled sd | width over one calibration's | each calibration: median [90 %] | identified in |\n"
                      "|---|---|---|---|---|---|\n";
  for (size_t j = 0; j < pooled.names.size(); ++j) {
    const PhysicalPosterior all = draw_summary(draws_of(pooled, j));
    double single_width = 0;
    int identified = 0;
    std::string each;
    for (int k = 0; k < c.pool; ++k) {
      const PhysicalPosterior one = draw_summary(draws_of(draws[k], j));
      single_width += (one.q95 - one.q05) / c.pool;
      each += fmt::format("{}{:.4g} [{:.4g}, {:.4g}]", k ? "; " : "", one.q50, one.q05, one.q95);
      identified += verdicts[k].at(j) == Verdict::identified;
    }
    const double ratio = (all.q95 - all.q05) / single_width;
    summary += fmt::format("{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{},{:.17g},{:.17g},{}\n", pooled.names[j], all.mean, all.sd,
                           all.q05, all.q50, all.q95, c.pool, single_width, ratio, identified);
    table += fmt::format("| {} | {:.4g} [{:.4g}, {:.4g}] | {:.3g} | {:.2f} | {} | {} of {} |\n", pooled.names[j], all.q50, all.q05,
                         all.q95, all.sd, ratio, each, identified, c.pool);
  }
  write_text_atomically((dir / "posterior_summary.csv").string(), summary);
  std::ostringstream md;
  md << "# Bayesian calibration, " << c.pool << " calibrations pooled\n\n"
     << "Reproduce: `" << c.command << "`\n\n"
     << "Each calibration draws its own replicates (the packing noise), design and adaptive runs, and so its own emulators; "
     << "one posterior is conditional on that draw. The " << c.pool << " calibrations here (first seeds " << c.first_seed << ", "
     << c.first_seed + kPoolSeedStride << (c.pool > 2 ? ", ..." : "") << "; each in `calibration_k/` with its own report) are "
     << "pooled as an equal mixture of their posteriors (`posterior_samples.csv`, all chains), so the interval carries the "
     << "spread between calibrations as well as each one's width. \"width over one calibration's\" is the pooled 90 % "
     << "interval's width over the mean of the single ones: what pooling adds.\n\n"
     << table << "\n"
     << "Each calibration's fit, model check, emulator diagnostics and predictive band are in its own `calibration_k/report.md`.\n";
  write_text_atomically((dir / "report.md").string(), md.str());
  std::fprintf(stderr, "pooled %d calibrations: %s\n", c.pool, (dir / "posterior_summary.csv").c_str());
  std::printf("posterior: %s\nreport: %s\n", (dir / "posterior_summary.csv").c_str(), (dir / "report.md").c_str());
  return 0;
}

}  // namespace demcal
