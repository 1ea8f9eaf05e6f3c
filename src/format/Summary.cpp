#include "format/Summary.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace liquepipe::io
{
namespace fs = std::filesystem;

toml::table& Summary::parent_of(std::string_view key, std::string& leaf)
{
  toml::table* t = &_table;
  std::size_t start = 0;
  for (std::size_t dot; (dot = key.find('.', start)) != std::string_view::npos; start = dot + 1)
  {
    const std::string part(key.substr(start, dot - start));
    auto [it, fresh] = t->insert(part, toml::table{});
    t = it->second.as_table();
    if (!t)
      throw std::logic_error("Summary: '" + part + "' is a value, not a table");
  }
  leaf = std::string(key.substr(start));
  return *t;
}

template <typename V>
Summary& Summary::put(std::string_view key, V&& value)
{
  std::string leaf;
  parent_of(key, leaf).insert_or_assign(leaf, std::forward<V>(value));
  return *this;
}

Summary& Summary::set(std::string_view key, double value) { return put(key, value); }
Summary& Summary::set(std::string_view key, std::int64_t value) { return put(key, value); }
Summary& Summary::set(std::string_view key, bool value) { return put(key, value); }
Summary& Summary::set(std::string_view key, std::string_view value)
{
  return put(key, std::string(value));
}
Summary& Summary::set(std::string_view key, toml::table table) { return put(key, std::move(table)); }

Summary& Summary::set(std::string_view key, const std::vector<double>& values)
{
  toml::array a;
  for (double v : values)
    a.push_back(v);
  return put(key, std::move(a));
}

Summary& Summary::set(std::string_view key, const std::vector<std::string>& values)
{
  toml::array a;
  for (auto& v : values)
    a.push_back(v);
  return put(key, std::move(a));
}

std::string Summary::text(const std::vector<std::string>& comment) const
{
  std::ostringstream out;
  for (auto& c : comment)
    out << "# " << c << "\n";
  out << _table << "\n";
  return out.str();
}

void Summary::write(MPI_Comm comm, const fs::path& file,
                    const std::vector<std::string>& comment) const
{
  int rank;
  MPI_Comm_rank(comm, &rank);
  if (rank != 0)
    return;
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out)
      throw std::runtime_error("cannot write '" + tmp.string() + "'");
    out << text(comment);
    if (!out)
      throw std::runtime_error("writing '" + tmp.string() + "' failed");
  }
  fs::rename(tmp, file);
}

} // namespace liquepipe::io
