#include "prediction.hpp"

#include <fmt/format.h>

#include <filesystem>

#include "numeric_csv.hpp"

namespace fs = std::filesystem;

namespace demcal {

PosteriorDraws read_posterior_samples(const std::string& given) {
  const std::string path = fs::is_directory(given) ? (fs::path(given) / "posterior_samples.csv").string() : given;
  const std::vector<std::string> header = read_csv_header(path, "posterior samples");
  const std::string hint = "expected the header of posterior_samples.csv: chain,iteration,<parameters>,log_post,...";
  if (header.size() < 4 || header[0] != "chain" || header[1] != "iteration")
    throw SpecError(path + ": " + hint);
  PosteriorDraws d;
  d.path = path;
  for (size_t k = 2; k < header.size() && header[k] != "log_post"; ++k) d.names.push_back(header[k]);
  if (d.names.empty() || d.names.size() + 2 == header.size()) throw SpecError(path + ": " + hint);
  std::vector<std::string> required = {"chain"};
  required.insert(required.end(), d.names.begin(), d.names.end());
  const NumericCsv t = read_numeric_csv(path, required, {}, "posterior samples", hint);
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const double chain = t.rows[r][0];
    const std::string where = path + ":" + std::to_string(t.line_numbers[r]);
    // Chains are written one after the other, numbered from 1.
    const bool same = !d.chains.empty() && chain == static_cast<double>(d.chains.size());
    if (!same && chain != static_cast<double>(d.chains.size() + 1))
      throw SpecError(where + ": chain " + fmt::format("{:g}", chain) + " out of order (expected chains 1, 2, ... one after the other)");
    if (chain == static_cast<double>(d.chains.size() + 1)) d.chains.emplace_back();
    d.chains.back().emplace_back(t.rows[r].begin() + 1, t.rows[r].end());
  }
  return d;
}

std::vector<std::vector<double>> interleaved_picks(const std::vector<std::vector<std::vector<double>>>& chains, int count) {
  std::vector<std::vector<double>> all;
  size_t longest = 0;
  for (const auto& c : chains) longest = std::max(longest, c.size());
  for (size_t i = 0; i < longest; ++i)
    for (const auto& c : chains)
      if (i < c.size()) all.push_back(c[i]);
  std::vector<std::vector<double>> out;
  for (int k = 0; k < count && !all.empty(); ++k) out.push_back(all[static_cast<size_t>((k + 0.5) * all.size() / count)]);
  return out;
}

}  // namespace demcal
