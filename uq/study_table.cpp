#include "study_table.hpp"

#include "option_table.hpp"
#include "study.hpp"

namespace demcal {

namespace {

const std::vector<OptionKey<StudyDefaults>>& study_rows() {
  static const std::string quantities = [] {
    std::string out;
    for (const std::string& q : kStudyQuantities) out += (out.empty() ? "" : "|") + q;
    return out;
  }();
  static const std::vector<OptionKey<StudyDefaults>> rows = {
      {{"study", "sizes", KeyKind::integer_list, nullptr, 10, 5e6, false, false, "cov-study: the particle counts (not given: --sizes)"},
       nullptr,
       [](StudyDefaults& d, const KeyValue& v) {
         for (const toml::node& x : *v.value.as_array()) d.sizes.push_back(static_cast<long>(*x.value<double>()));
       }},
      {{"study", "seeds", KeyKind::integer, nullptr, 2, 1e6, false, false, "replicas per size (not given: --seeds)"},
       nullptr,
       [](StudyDefaults& d, const KeyValue& v) { d.seeds = static_cast<int>(*v.value.value<double>()); }},
      {{"study", "threshold", KeyKind::number, "0.05", 0, 1, true, true, "cov-study: the cov_ci threshold for the critical N"},
       &StudyDefaults::threshold},
      {{"study", "quantities", KeyKind::text_list, "[\"E0_pa\", \"q_ult_pa\"]", 0, 0, false, false,
        "cov-study: the quantities the critical N follows", quantities.c_str()},
       nullptr,
       [](StudyDefaults& d, const KeyValue& v) {
         for (const toml::node& x : *v.value.as_array()) d.quantities.push_back(*x.value<std::string>());
       }},
  };
  return rows;
}

}  // namespace

StudyDefaults load_study_defaults(const std::string& spec_path) {
  return load_option_table<StudyDefaults>(spec_path, study_rows());
}

std::string describe_study_keys() { return describe_option_table<StudyDefaults>(study_rows()); }

std::string study_key_default(const std::string& key) { return option_default<StudyDefaults>(study_rows(), key); }

}  // namespace demcal
