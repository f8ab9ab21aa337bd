#include "condition_emulator.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "prediction.hpp"
#include "spec.hpp"
#include "study.hpp"
#include "summaries.hpp"

namespace fs = std::filesystem;

namespace demcal {

namespace {
constexpr const char* kFormat = "demcal condition emulators 1";
}  // namespace

ConditionEmulator condition_emulator(const CalibrationProblem& problem, const BayesResult& r, int draws) {
  if (r.likelihood.block_conditions().empty()) throw std::invalid_argument("condition_emulator: the calibration has no control inputs");
  ConditionEmulator e;
  e.conditions = target_conditions(problem);
  e.parameters = problem.parameters;
  e.summaries = lab_summary_names(problem.targets.front());
  e.emulators = r.likelihood.emulators();
  if (e.emulators.size() != e.summaries.size()) throw std::invalid_argument("condition_emulator: one emulator per summary kind expected");
  for (size_t k = 0; k < e.summaries.size(); ++k) e.noise_variance.push_back(r.noise_covariance[k][k] * r.inflation[k]);
  e.draws = interleaved_picks(r.chains.chains, draws);
  return e;
}

std::string condition_emulator_json(const ConditionEmulator& e) {
  nlohmann::ordered_json j;
  j["format"] = kFormat;
  nlohmann::ordered_json conditions = nlohmann::ordered_json::array();
  for (size_t i = 0; i < e.conditions.names.size(); ++i)
    conditions.push_back({{"name", e.conditions.names[i]}, {"lower", e.conditions.lower[i]}, {"upper", e.conditions.upper[i]},
                          {"log_scale", static_cast<bool>(e.conditions.log_scale[i])}});
  j["conditions"] = conditions;
  nlohmann::ordered_json parameters = nlohmann::ordered_json::array();
  for (const Parameter& p : e.parameters)
    parameters.push_back({{"name", p.name}, {"lower", p.lower}, {"upper", p.upper}, {"log_scale", p.log_scale}});
  j["parameters"] = parameters;
  nlohmann::ordered_json emulators = nlohmann::ordered_json::array();
  for (size_t k = 0; k < e.summaries.size(); ++k) {
    const GaussianProcess& gp = e.emulators[k];
    const GaussianProcessFit& f = gp.hyperparameters();
    emulators.push_back({{"summary", e.summaries[k]}, {"noise_variance", e.noise_variance[k]}, {"scales", f.scales},
                         {"amplitude", f.amplitude}, {"output_mean", f.output_mean}, {"output_sd", f.output_sd},
                         {"trend", gp.has_trend()}, {"inputs", gp.inputs()}, {"outputs", gp.outputs()},
                         {"nuggets", gp.noise_variances()}});
  }
  j["emulators"] = emulators;
  j["draws"] = e.draws;
  return j.dump() + "\n";
}

std::string condition_emulator_path(const std::string& given) {
  return fs::is_directory(given) ? (fs::path(given) / "emulators.json").string()
                                 : (fs::path(given).parent_path() / "emulators.json").string();
}

ConditionEmulator read_condition_emulator(const std::string& given) {
  const std::string path = fs::is_directory(given) || fs::path(given).filename() != "emulators.json" ? condition_emulator_path(given) : given;
  ConditionEmulator e;
  std::ifstream in(path);
  if (!in) return e;
  e.path = path;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (j.at("format").get<std::string>() != kFormat)
      throw SpecError(path + ": format " + j.at("format").dump() + ", expected \"" + kFormat + "\"");
    for (const auto& c : j.at("conditions")) {
      const std::string name = c.at("name").get<std::string>();
      if (name != "confining_pa" && name != "void_ratio" && name != "relative_density")
        throw SpecError(path + ": condition " + name + ", expected confining_pa, void_ratio or relative_density");
      e.conditions.names.push_back(name);
      e.conditions.lower.push_back(c.at("lower").get<double>());
      e.conditions.upper.push_back(c.at("upper").get<double>());
      e.conditions.log_scale.push_back(c.at("log_scale").get<bool>());
    }
    for (const auto& p : j.at("parameters"))
      e.parameters.push_back({p.at("name").get<std::string>(), p.at("lower").get<double>(), p.at("upper").get<double>(),
                              p.at("log_scale").get<bool>()});
    for (const auto& g : j.at("emulators")) {
      GaussianProcessFit f;
      f.scales = g.at("scales").get<std::vector<double>>();
      f.amplitude = g.at("amplitude").get<double>();
      f.output_mean = g.at("output_mean").get<double>();
      f.output_sd = g.at("output_sd").get<double>();
      const auto inputs = g.at("inputs").get<std::vector<std::vector<double>>>();
      if (f.scales.size() != e.parameters.size() + e.conditions.names.size())
        throw SpecError(fmt::format("{}: emulator {} has {} scales, expected one per parameter and condition ({})", path,
                                    g.at("summary").dump(), f.scales.size(), e.parameters.size() + e.conditions.names.size()));
      for (const auto& x : inputs)
        if (x.size() != f.scales.size()) throw SpecError(path + ": emulator " + g.at("summary").dump() + ": a design point of the wrong size");
      e.summaries.push_back(g.at("summary").get<std::string>());
      e.noise_variance.push_back(g.at("noise_variance").get<double>());
      e.emulators.push_back(GaussianProcess::with_hyperparameters(inputs, g.at("outputs").get<std::vector<double>>(),
                                                                  g.at("nuggets").get<std::vector<double>>(), f, g.at("trend").get<bool>()));
    }
    e.draws = j.at("draws").get<std::vector<std::vector<double>>>();
    for (const auto& u : e.draws)
      if (u.size() != e.parameters.size()) throw SpecError(path + ": a posterior draw of the wrong size");
  } catch (const SpecError&) {
    throw;
  } catch (const std::exception& ex) {
    throw SpecError(path + ": not a calibration's emulators.json (" + ex.what() + ")");
  }
  if (e.summaries.empty() || e.draws.empty() || e.conditions.names.empty())
    throw SpecError(path + ": no emulators, conditions or posterior draws");
  return e;
}

std::vector<double> target_unit_conditions(const ConditionEmulator& e, const LabCurve& t) {
  if (lab_summary_names(t) != e.summaries)
    throw SpecError(fmt::format("{}: its summaries ({}) are not those the calibration's emulators give ({})", t.path,
                                fmt::join(lab_summary_names(t), " "), fmt::join(e.summaries, " ")));
  std::vector<double> values;
  for (const std::string& n : e.conditions.names) {
    const double v = target_condition_value(n, t);
    if (n != "confining_pa" && !(v >= 0))
      throw SpecError(fmt::format("{}: the calibration's emulators take each test's {}; give it as FILE@CONFINING_PA@{}=VALUE", t.path, n,
                                  n == "void_ratio" ? "e0" : "relative_density"));
    values.push_back(v);
  }
  return e.conditions.to_unit(values);
}

ConditionPrediction predict_conditions(const ConditionEmulator& e, const std::vector<double>& x, uint64_t seed) {
  return emulated_prediction(e.emulators, e.noise_variance, e.draws, x, seed);
}

std::vector<EmulatedTarget> emulated_targets(const ConditionEmulator& e, const std::vector<LabCurve>& targets,
                                             const std::vector<std::vector<double>>& dem_summaries, uint64_t seed) {
  std::vector<EmulatedTarget> out;
  size_t offset = 0;  // the target's first summary in a run's
  constexpr double kRangeTolerance = 1e-9;
  for (size_t t = 0; t < targets.size(); ++t) {
    const LabCurve& lab = targets[t];
    const std::vector<double> x = target_unit_conditions(e, lab);
    EmulatedTarget et;
    for (size_t i = 0; i < x.size(); ++i) {
      et.conditions.push_back(target_condition_value(e.conditions.names[i], lab));
      et.extrapolated = et.extrapolated || x[i] < -kRangeTolerance || x[i] > 1 + kRangeTolerance;
    }
    const ConditionPrediction p = predict_conditions(e, x, seed + t);
    const std::vector<double> observed = curve_summaries(lab.axial_strain, lab.q_pa, lab.volumetric_strain, lab.broken_bond_fraction);
    for (size_t k = 0; k < e.summaries.size(); ++k) {
      EmulatedSummary s{e.summaries[k], observed[k], p.q05[k], p.q50[k], p.q95[k]};
      for (const std::vector<double>& run : dem_summaries) {
        const double v = offset + k < run.size() ? run[offset + k] : NAN;
        if (!std::isfinite(v)) continue;
        s.dem_runs += 1;
        s.dem_inside += v >= s.q05 && v <= s.q95;
      }
      et.summaries.push_back(s);
    }
    offset += e.summaries.size();
    out.push_back(std::move(et));
  }
  return out;
}

std::string emulated_csv(const ConditionEmulator& e, const std::vector<LabCurve>& targets, const std::vector<EmulatedTarget>& emulated) {
  std::string csv = "target";
  for (const std::string& n : e.conditions.names) csv += "," + n;
  csv += ",extrapolated,summary,lab,q05,q50,q95,lab_inside,dem_runs,dem_inside\n";
  for (size_t t = 0; t < emulated.size(); ++t)
    for (const EmulatedSummary& s : emulated[t].summaries) {
      csv += csv_field(targets[t].path);
      for (double c : emulated[t].conditions) csv += fmt::format(",{}", c);
      csv += fmt::format(",{},{},{},{},{},{},{},{},{}\n", emulated[t].extrapolated ? 1 : 0, s.name, s.lab, s.q05, s.q50, s.q95,
                         s.lab >= s.q05 && s.lab <= s.q95 ? 1 : 0, s.dem_runs, s.dem_inside);
    }
  return csv;
}

}  // namespace demcal
