// cablepath calibrate: the small CSV tables of the calibration and validation (a header row of
// column names, then rows of cells), read with errors that name the file, the line, the column and
// the value.
#pragma once

#include <string>
#include <vector>

namespace cablepath {

struct CsvTable {
  struct Row {
    int line = 0;                    // 1-based line number in the file
    std::vector<std::string> cells;  // trimmed, one per header column
  };
  std::string file;
  std::vector<std::string> header;
  std::vector<Row> rows;

  // Index of the column `name`. Throws std::runtime_error naming the file and the columns it has.
  int Column(const std::string& name) const;
  // The cell of `row` in column `col` as a finite number. Throws std::runtime_error naming the
  // file, line, column and the text.
  double Number(const Row& row, int col) const;
  // "file 'F' line N": the start of every error message about a row.
  std::string Where(const Row& row) const;
};

// Reads a comma-separated file: blank lines and lines starting with '#' are skipped, the first
// other line is the header; cells are trimmed of spaces (and a trailing CR). Throws
// std::runtime_error naming the file (not readable, no header, an empty or duplicate column name)
// or the line (a row with a different number of cells than the header).
CsvTable ReadCsv(const std::string& path);

}  // namespace cablepath
