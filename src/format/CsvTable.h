// liquepipe — CSV tables with named columns: the one writer and the one
// reader of pipe.csv, drag.csv, levels.csv, study.csv, fit.csv and the
// others.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <mpi.h>

namespace liquepipe::io
{

/// @brief The shortest text that reads back as the same double ("0.1",
/// "1e-300", "nan", "inf"): a table written with it is exact, so two runs
/// are the same run only if their files are the same bytes.
std::string format_number(double value);

/// @brief A cell as CSV writes it: as it is, or in double quotes (quotes
/// doubled) when it holds a comma, a quote or a line break.
std::string csv_cell(std::string_view text);

/// @brief A CSV table written row by row on rank 0 of `comm` (other ranks:
/// no-op), its columns addressed by name. Every row is flushed, so a
/// stopped run leaves the rows it has done.
class CsvTable
{
public:
  /// One row, filled by column name; cells not set stay empty.
  class Row
  {
  public:
    /// @brief Set a number (written in its shortest exact text).
    /// @pre `column` is one of the table's columns (else std::logic_error)
    Row& set(std::string_view column, double value);
    /// @brief Set a text cell (quoted if it must be).
    Row& set_text(std::string_view column, std::string_view text);

  private:
    friend class CsvTable;
    explicit Row(const CsvTable& table);
    const CsvTable* _table;
    std::vector<std::string> _cells;
  };

  /// @brief Create (truncate) `file` with the header line `columns`.
  /// @throws std::runtime_error naming the file if it cannot be written
  CsvTable(MPI_Comm comm, const std::filesystem::path& file,
           std::vector<std::string> columns);
  ~CsvTable();
  CsvTable(const CsvTable&) = delete;
  CsvTable& operator=(const CsvTable&) = delete;

  /// An empty row of this table.
  Row row() const { return Row(*this); }
  /// @brief Append a row.
  void write(const Row& row);
  /// @brief Append a line as it is (rows of an earlier run, copied verbatim).
  void write_line(const std::string& line);

  const std::vector<std::string>& columns() const { return _columns; }
  /// The header line as written ("t,w_x,...").
  std::string header() const;

private:
  std::FILE* _f = nullptr;
  std::vector<std::string> _columns;
  std::map<std::string, std::size_t, std::less<>> _index;
  std::size_t index_of(std::string_view column) const;
};

/// @brief A CSV file read whole: the header and the cells of each row as
/// text, numbers by column name. Lines that are empty or start with '#'
/// are skipped; cells in double quotes are unquoted.
class CsvData
{
public:
  /// @throws std::runtime_error naming the file if it cannot be read or has
  /// no header line
  static CsvData read(const std::filesystem::path& file);

  const std::filesystem::path& file() const { return _file; }
  const std::vector<std::string>& header() const { return _header; }
  std::size_t rows() const { return _cells.size(); }
  /// Index of a column, or -1.
  int column(std::string_view name) const;
  /// The cell's text ("" past the end of a short row).
  const std::string& text(std::size_t row, int column) const;
  /// The cell as a number; NaN when it is not one (or missing).
  double number(std::size_t row, int column) const;
  /// The file's line number of a row (for messages).
  int line(std::size_t row) const { return _lines[row]; }
  /// The comma-separated column names (for messages).
  std::string header_list() const;

private:
  std::filesystem::path _file;
  std::vector<std::string> _header;
  std::vector<std::vector<std::string>> _cells;
  std::vector<int> _lines;
};

/// @brief Split one CSV line into cells (quoted cells unquoted, spaces
/// around cells and a trailing CR dropped).
std::vector<std::string> split_csv_line(std::string_view line);

} // namespace liquepipe::io
