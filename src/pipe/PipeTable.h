// liquepipe — pipe.csv: the columns of a coupled run's table, once, and the
// row of a time step.
#pragma once

#include "format/CsvTable.h"
#include "pipe/PipeSoilInteraction.h"

#include <string>
#include <vector>

namespace liquepipe
{

/// @brief The columns of pipe.csv, in file order (t, w_x, w_y, ..., travel).
const std::vector<std::string>& pipe_table_columns();

/// @brief The columns a measured curve can be compared with (calibration):
/// the physical ones, not the bookkeeping (iterations, step sizes, flags).
const std::vector<std::string>& pipe_curve_columns();

/// @brief SI unit of a pipe.csv column ("m", "m/s", "N/m", "Pa", "Pa s",
/// "s", "" for counts and flags).
std::string pipe_column_unit(const std::string& column);

/// @brief The row of one time step.
io::CsvTable::Row pipe_table_row(const io::CsvTable& table, const StepRecord& step);

} // namespace liquepipe
