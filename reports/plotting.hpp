#pragma once
// What every report's plots share: the gnuplot terminal settings and running a script.
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace demcal {

inline const char* gnuplot_preamble() {
  return "set terminal svg size 760,500 dynamic font 'sans,13' background rgb 'white'\nset encoding utf8\nset grid\n";
}

// Text for a single-quoted gnuplot string in enhanced mode: an underscore prints as itself (not
// as a subscript), so spec keys read as typed.
inline std::string gnuplot_text(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '_') out += '\\';
    out += c;
  }
  return out;
}

// Runs `gnuplot script` inside dir; throws naming the script when gnuplot fails or is missing.
inline void run_gnuplot(const std::string& dir, const std::string& script) {
  const std::string cmd = "cd '" + dir + "' && gnuplot " + script + " 2> gnuplot.log";
  if (std::system(cmd.c_str()) != 0)
    throw std::runtime_error(dir + "/" + script + ": gnuplot failed (is gnuplot-nox installed? see gnuplot.log)");
}

}  // namespace demcal
