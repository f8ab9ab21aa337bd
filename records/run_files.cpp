#include "run_files.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "temporary_path.hpp"

namespace demcal {

void write_text_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = unique_temporary_path(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot write " + tmp);
    out << text;
    out.close();
    if (!out) {
      std::remove(tmp.c_str());
      throw std::runtime_error(path + ": write failed (disk full?)");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename " + tmp);
  }
}

void write_curve_csv(const std::string& path, const std::vector<CurveRow>& curve) {
  std::string text;
  for (int c = 0; c < kCurveColumnCount; ++c) text += std::string(c ? "," : "") + curve_column_name(c);
  text += "\n";
  for (const CurveRow& r : curve) {
    for (int c = 0; c < kCurveColumnCount; ++c) text += fmt::format("{}{:.17g}", c ? "," : "", curve_value(r, c));
    text += "\n";
  }
  write_text_atomically(path, text);
}

std::string lab_file_label(const std::string& path) {
  const std::filesystem::path p(path);
  const std::string folder = p.parent_path().filename().string();
  return folder.empty() || folder == "." ? p.filename().string() : folder + "/" + p.filename().string();
}

}  // namespace demcal
