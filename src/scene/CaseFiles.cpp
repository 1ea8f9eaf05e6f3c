#include "scene/CaseFiles.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace liquepipe::io
{
namespace fs = std::filesystem;

toml::table read_toml(const fs::path& file)
{
  // (toml++ reports an unreadable file as a parse error at line 0)
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    throw std::runtime_error(fmt::format("{}: cannot read the file: {}", file.string(),
                                         fs::exists(file, ec) ? "not a regular file (a directory?)"
                                                              : "it does not exist"));
  try
  {
    return toml::parse_file(file.string());
  }
  catch (const toml::parse_error& e)
  {
    throw std::runtime_error(fmt::format("{}: not valid TOML (line {}): {}", file.string(),
                                         e.source().begin.line, e.description()));
  }
}

void refuse(const fs::path& file, const std::string& key, const std::string& what)
{
  throw std::runtime_error(file.string() + ": key '" + key + "': " + what);
}

fs::path relative_to(const fs::path& file, const std::string& value)
{
  return fs::path(value).is_absolute() ? fs::path(value) : file.parent_path() / value;
}

void require_dotted(const fs::path& file, const std::string& where, const std::string& key,
                    const std::string& example)
{
  if (key.find('.') == std::string::npos)
    refuse(file, where, "must be a dotted scene key in quotes, e.g. \"" + example + "\"");
}

void set_key(toml::table& t, const std::string& key, const toml::node& value)
{
  toml::table* tab = &t;
  std::size_t start = 0;
  for (std::size_t dot; (dot = key.find('.', start)) != std::string::npos; start = dot + 1)
  {
    const std::string part = key.substr(start, dot - start);
    if (!tab->contains(part))
      tab->insert(part, toml::table{});
    tab = (*tab)[part].as_table();
    if (!tab)
      throw std::runtime_error("'" + key + "' runs through a value, not a table");
  }
  const std::string leaf = key.substr(start);
  const toml::node* old = tab->get(leaf);
  if (old and old->is_integer() and value.is_floating_point()
      and std::floor(value.as_floating_point()->get()) == value.as_floating_point()->get()
      and std::abs(value.as_floating_point()->get()) < 9e18) // representable
    tab->insert_or_assign(leaf, std::int64_t(value.as_floating_point()->get()));
  else if (old and old->is_floating_point() and value.is_integer())
    tab->insert_or_assign(leaf, double(value.as_integer()->get()));
  else
    tab->insert_or_assign(leaf, value);
}

std::vector<std::pair<std::string, double>> summary_numbers(const fs::path& file)
{
  std::vector<std::pair<std::string, double>> out;
  try
  {
    toml::table t = toml::parse_file(file.string());
    for (auto&& [k, v] : t)
      if (auto x = v.value<double>(); x and !v.is_boolean())
        out.emplace_back(std::string(k.str()), *x);
  }
  catch (const std::exception&)
  {
  }
  return out;
}

std::string join(const std::vector<std::string>& items)
{
  std::string s;
  for (auto& x : items)
    s += (s.empty() ? "" : ", ") + x;
  return s;
}

} // namespace liquepipe::io
