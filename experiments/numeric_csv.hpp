#pragma once
// A CSV of numbers with a header row, as lab curves and clump templates are written: '#' lines and
// blank lines are skipped, cells are trimmed, and every problem raises SpecError naming the file
// and line (missing file, missing column, wrong number of cells, a non-numeric cell, no data).
#include <string>
#include <vector>

#include "spec.hpp"

namespace demcal {

struct NumericCsv {
  std::string path;
  std::vector<std::string> columns;           // the requested columns that the file has, in request order
  std::vector<std::vector<double>> rows;      // per data row, values of `columns`
  std::vector<int> line_numbers;              // file line of each row, for later messages
  int index(const std::string& column) const;  // -1 when the file does not have it
};

// The header's cells (the first line that is neither blank nor a '#' comment), trimmed; SpecError
// naming the file when it cannot be opened or has no header. what names the kind of file.
std::vector<std::string> read_csv_header(const std::string& path, const std::string& what);

// required columns must be in the header, optional ones may be; other columns are ignored and
// never parsed. what names the kind of file in messages ("lab curve", "clump template");
// header_hint says what the header must hold.
NumericCsv read_numeric_csv(const std::string& path, const std::vector<std::string>& required,
                            const std::vector<std::string>& optional, const std::string& what,
                            const std::string& header_hint);

}  // namespace demcal
