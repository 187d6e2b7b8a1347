#include "calibrate/table.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

namespace cablepath {
namespace {

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> SplitCells(const std::string& line) {
  std::vector<std::string> cells;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    cells.push_back(Trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return cells;
}

}  // namespace

std::string CsvTable::Where(const Row& row) const { return "file '" + file + "' line " + std::to_string(row.line); }

int CsvTable::Column(const std::string& name) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  std::string list;
  for (const auto& h : header) list += (list.empty() ? "" : ",") + h;
  throw std::runtime_error("file '" + file + "': no column '" + name + "' (header: " + list + ")");
}

double CsvTable::Number(const Row& row, int col) const {
  const std::string& text = row.cells[col];
  // strtod, not stod: the whole cell must be the number, and "nan"/"inf" are refused below.
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v))
    throw std::runtime_error(Where(row) + ", column " + header[col] + ": not a finite number: '" + text + "'");
  return v;
}

CsvTable ReadCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("file '" + path + "': cannot be read");
  CsvTable t;
  t.file = path;
  std::string line;
  int lineno = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++lineno;
    // A UTF-8 byte order mark (spreadsheet exports) is not part of the first column's name, as in
    // the motion CSVs.
    if (lineno == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    std::vector<std::string> cells = SplitCells(trimmed);
    if (!have_header) {
      for (size_t i = 0; i < cells.size(); ++i) {
        if (cells[i].empty())
          throw std::runtime_error("file '" + path + "' line " + std::to_string(lineno) + ": header column " +
                                   std::to_string(i + 1) + " has no name");
        for (size_t j = 0; j < i; ++j)
          if (cells[j] == cells[i])
            throw std::runtime_error("file '" + path + "' line " + std::to_string(lineno) + ": duplicate column '" +
                                     cells[i] + "'");
      }
      t.header = std::move(cells);
      have_header = true;
      continue;
    }
    if (cells.size() != t.header.size())
      throw std::runtime_error("file '" + path + "' line " + std::to_string(lineno) + ": " +
                               std::to_string(cells.size()) + " cells, the header has " +
                               std::to_string(t.header.size()));
    t.rows.push_back({lineno, std::move(cells)});
  }
  if (!have_header) throw std::runtime_error("file '" + path + "': empty (no header row)");
  return t;
}

}  // namespace cablepath
