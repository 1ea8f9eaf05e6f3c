#include "format/CsvTable.h"

#include <algorithm>

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace liquepipe::io
{
namespace fs = std::filesystem;

std::string format_number(double value)
{
  char buffer[32];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, end);
}

std::string csv_cell(std::string_view text)
{
  if (text.find_first_of(",\"\n\r") == std::string_view::npos)
    return std::string(text);
  std::string out = "\"";
  for (char c : text)
  {
    if (c == '"')
      out += '"';
    out += c;
  }
  return out + '"';
}

//-----------------------------------------------------------------------------
CsvTable::Row::Row(const CsvTable& table)
    : _table(&table), _cells(table._columns.size())
{
}

CsvTable::Row& CsvTable::Row::set(std::string_view column, double value)
{
  _cells[_table->index_of(column)] = format_number(value);
  return *this;
}

CsvTable::Row& CsvTable::Row::set_text(std::string_view column, std::string_view text)
{
  _cells[_table->index_of(column)] = csv_cell(text);
  return *this;
}

CsvTable::CsvTable(MPI_Comm comm, const fs::path& file, std::vector<std::string> columns)
    : _columns(std::move(columns))
{
  for (std::size_t i = 0; i < _columns.size(); ++i)
    if (!_index.emplace(_columns[i], i).second)
      throw std::logic_error("CsvTable: column '" + _columns[i] + "' listed twice");
  int rank;
  MPI_Comm_rank(comm, &rank);
  if (rank != 0)
    return;
  _f = std::fopen(file.c_str(), "w");
  if (!_f)
    throw std::runtime_error("cannot write '" + file.string() + "'");
  write_line(header());
}

CsvTable::~CsvTable()
{
  if (_f)
    std::fclose(_f);
}

std::size_t CsvTable::index_of(std::string_view column) const
{
  auto it = _index.find(column);
  if (it == _index.end())
    throw std::logic_error("CsvTable: no column '" + std::string(column) + "' in " + header());
  return it->second;
}

std::string CsvTable::header() const
{
  std::string h;
  for (std::size_t i = 0; i < _columns.size(); ++i)
    h += (i ? "," : "") + csv_cell(_columns[i]);
  return h;
}

void CsvTable::write(const Row& row)
{
  if (row._table != this)
    throw std::logic_error("CsvTable: a row of another table");
  std::string line;
  for (std::size_t i = 0; i < row._cells.size(); ++i)
    line += (i ? "," : "") + row._cells[i];
  write_line(line);
}

void CsvTable::write_line(const std::string& line)
{
  if (!_f)
    return;
  std::fputs(line.c_str(), _f);
  std::fputc('\n', _f);
  std::fflush(_f);
}

//-----------------------------------------------------------------------------
std::vector<std::string> split_csv_line(std::string_view line)
{
  std::vector<std::string> out;
  std::string cell;
  bool quoted = false, was_quoted = false;
  auto finish = [&]()
  {
    if (!was_quoted)
    {
      while (!cell.empty() and (cell.back() == ' ' or cell.back() == '\r'))
        cell.pop_back();
      const auto first = cell.find_first_not_of(' ');
      cell.erase(0, first == std::string::npos ? cell.size() : first);
    }
    out.push_back(cell);
    cell.clear();
    was_quoted = false;
  };
  for (std::size_t i = 0; i < line.size(); ++i)
  {
    const char c = line[i];
    if (quoted)
    {
      if (c == '"' and i + 1 < line.size() and line[i + 1] == '"')
        cell += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        cell += c;
    }
    else if (c == '"' and cell.find_first_not_of(' ') == std::string::npos)
    {
      cell.clear();
      quoted = was_quoted = true;
    }
    else if (c == ',')
      finish();
    else if (!(was_quoted and (c == ' ' or c == '\r')))
      cell += c;
  }
  finish();
  return out;
}

CsvData CsvData::read(const fs::path& file)
{
  std::ifstream in(file);
  if (!in)
    throw std::runtime_error("cannot read '" + file.string() + "'");
  CsvData d;
  d._file = file;
  std::string line;
  int n = 0;
  while (std::getline(in, line))
  {
    ++n;
    if (line.empty() or line[0] == '#' or line == "\r")
      continue;
    // A quoted cell may hold line breaks (csv_cell writes them as they
    // are): a record goes on while its quotes are unbalanced.
    const int first_line = n;
    for (std::string more; std::count(line.begin(), line.end(), '"') % 2 == 1
                           and std::getline(in, more);)
      line += '\n' + more, ++n;
    auto cells = split_csv_line(line);
    if (d._header.empty())
      d._header = std::move(cells);
    else
    {
      d._cells.push_back(std::move(cells));
      d._lines.push_back(first_line);
    }
  }
  if (d._header.empty())
    throw std::runtime_error("'" + file.string() + "' is empty (a CSV file with a header line)");
  return d;
}

int CsvData::column(std::string_view name) const
{
  for (std::size_t i = 0; i < _header.size(); ++i)
    if (_header[i] == name)
      return int(i);
  return -1;
}

const std::string& CsvData::text(std::size_t row, int column) const
{
  static const std::string empty;
  const auto& cells = _cells.at(row);
  return column >= 0 and std::size_t(column) < cells.size() ? cells[column] : empty;
}

double CsvData::number(std::size_t row, int column) const
{
  const std::string& t = text(row, column);
  double v = std::numeric_limits<double>::quiet_NaN();
  // strtod, not stod: "nan", "inf" and subnormals read, nothing throws.
  char* end = nullptr;
  const double x = std::strtod(t.c_str(), &end);
  if (!t.empty() and end == t.c_str() + t.size())
    v = x;
  return v;
}

std::string CsvData::header_list() const
{
  std::string s;
  for (auto& h : _header)
    s += (s.empty() ? "" : ", ") + h;
  return s;
}

} // namespace liquepipe::io
