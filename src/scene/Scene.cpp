#include "scene/Scene.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace liquepipe::io
{
namespace
{
std::string format_number(double x)
{
  std::ostringstream s;
  s.precision(12);
  s << x;
  return s.str();
}

std::size_t edit_distance(std::string_view a, std::string_view b)
{
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j)
    row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
  {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
    {
      std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1,
                         diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

void collect_leaves(const toml::table& t, const std::string& prefix,
                    std::vector<std::string>& out)
{
  for (auto&& [k, node] : t)
  {
    std::string key = prefix.empty() ? std::string(k.str())
                                     : prefix + "." + std::string(k.str());
    if (auto sub = node.as_table())
      collect_leaves(*sub, key, out);
    else
      out.push_back(key);
  }
}

// Insert `value` at dotted `key` in `t`, creating sub-tables.
template <typename T>
void insert_dotted(toml::table& t, const std::string& key, T&& value)
{
  toml::table* cur = &t;
  std::size_t start = 0;
  while (true)
  {
    std::size_t dot = key.find('.', start);
    std::string part = key.substr(start, dot - start);
    if (dot == std::string::npos)
    {
      cur->insert_or_assign(part, std::forward<T>(value));
      return;
    }
    if (!cur->contains(part))
      cur->insert(part, toml::table{});
    cur = (*cur)[part].as_table();
    start = dot + 1;
  }
}
} // namespace

bool Range::contains(double x) const
{
  if (!std::isfinite(x))
    return false;
  bool lo = min_inclusive ? x >= min : x > min;
  bool hi = max_inclusive ? x <= max : x < max;
  return lo and hi;
}

std::string Range::describe(std::string_view name) const
{
  std::string s;
  bool has_lo = std::isfinite(min), has_hi = std::isfinite(max);
  std::string u = unit.empty() ? "" : " " + unit;
  if (has_lo and has_hi)
    s = format_number(min) + (min_inclusive ? " <= " : " < ") + std::string(name)
        + (max_inclusive ? " <= " : " < ") + format_number(max) + u;
  else if (has_lo)
    s = std::string(name) + (min_inclusive ? " >= " : " > ") + format_number(min)
        + u;
  else if (has_hi)
    s = std::string(name) + (max_inclusive ? " <= " : " < ") + format_number(max)
        + u;
  else
    s = "any finite number" + u;
  return s;
}

Scene::Scene(toml::table table, std::string file)
    : _table(std::move(table)), _file(std::move(file))
{
}

Scene Scene::from_file(const std::filesystem::path& file)
{
  // A directory opens as an empty stream on Linux and would be reported as
  // a scene without keys (e.g. a missing scene.name).
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw SceneError(file.string()
                     + ": is a directory, not a scene file (give the .toml file, "
                       "e.g. demos/flotation/pipe3.toml)");
  std::ifstream in(file);
  if (!in)
  {
    throw SceneError(file.string()
                     + ": cannot read the scene file (does it exist and is it "
                       "readable?)");
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  return from_string(buffer.str(), file.string());
}

Scene Scene::from_string(std::string_view text, std::string name)
{
  try
  {
    return Scene(toml::parse(text, name), name);
  }
  catch (const toml::parse_error& e)
  {
    std::ostringstream s;
    s << name << ":" << e.source().begin.line << ":" << e.source().begin.column
      << ": not valid TOML: " << e.description();
    throw SceneError(s.str());
  }
}

toml::node_view<const toml::node> Scene::lookup(const std::string& key) const
{
  return _table.at_path(key);
}

bool Scene::has(const std::string& key) const { return bool(lookup(key)); }

std::string Scene::value_text(const std::string& key) const
{
  auto node = lookup(key);
  if (!node)
    return "<missing>";
  std::ostringstream s;
  if (auto str = node.as_string())
    s << '"' << str->get() << '"';
  else if (auto d = node.as_floating_point())
    s << format_number(d->get());
  else if (auto arr = node.as_array(); arr and arr->is_homogeneous<double>())
  {
    // Lists of numbers as the user wrote them, not at full precision.
    s << "[";
    for (std::size_t i = 0; i < arr->size(); ++i)
      s << (i ? ", " : "") << format_number(*arr->get(i)->value<double>());
    s << "]";
  }
  else
    node.visit([&s](auto&& n) { s << n; });
  return s.str();
}

void Scene::fail(const std::string& key, const std::string& what) const
{
  throw SceneError(_file + ": key '" + key + "' = " + value_text(key) + ": "
                   + what);
}

void Scene::fail_missing(const std::string& key, const std::string& expected) const
{
  // A required key is absent: a misspelt sibling is the likely cause. A
  // misspelling keeps most of the name: at most 3 edits, and at most half
  // of the shorter name ('zone.to' is no misspelt 'zone.from').
  const std::size_t dot = key.rfind('.');
  const std::string table = dot == std::string::npos ? "" : key.substr(0, dot);
  const std::string leaf = key.substr(dot + 1);
  std::vector<std::string> leaves;
  collect_leaves(_table, "", leaves);
  for (auto& other : leaves)
  {
    const std::size_t od = other.rfind('.');
    const std::string otable = od == std::string::npos ? "" : other.substr(0, od);
    const std::string oleaf = other.substr(od + 1);
    const std::size_t edits
        = std::min<std::size_t>(3, std::max<std::size_t>(1, std::min(oleaf.size(), leaf.size()) / 2));
    if (otable == table and !_used.count(other) and !_ignored.count(other)
        and edit_distance(oleaf, leaf) <= edits)
      throw SceneError(_file + ": key '" + other + "' = " + value_text(other)
                       + ": is not a key this scene uses; did you mean '" + key
                       + "'? (" + expected + ")");
  }
  fail(key, "is missing; " + expected);
}

template <typename T>
void Scene::record(const std::string& key, T value)
{
  _used.insert(key);
  insert_dotted(_resolved, key, std::move(value));
}

double Scene::number(const std::string& key, std::optional<double> fallback,
                     const Range& range)
{
  std::string leaf = key.substr(key.rfind('.') + 1);
  auto node = lookup(key);
  double x;
  if (!node)
  {
    if (!fallback)
      fail_missing(key, "expected a number, " + range.describe(leaf));
    x = *fallback;
  }
  else if (auto v = node.value<double>(); v and (node.is_floating_point()
                                                 or node.is_integer()))
    x = *v;
  else
    fail(key, "is not a number; allowed: " + range.describe(leaf));
  if (!range.contains(x))
    fail(key, "is out of range; allowed: " + range.describe(leaf));
  record(key, x);
  return x;
}

std::int64_t Scene::integer(const std::string& key,
                            std::optional<std::int64_t> fallback,
                            const Range& range)
{
  std::string leaf = key.substr(key.rfind('.') + 1);
  auto node = lookup(key);
  std::int64_t n;
  if (!node)
  {
    if (!fallback)
      fail_missing(key, "expected a whole number, " + range.describe(leaf));
    n = *fallback;
  }
  else if (node.is_integer())
    n = *node.value<std::int64_t>();
  else
    fail(key, "is not a whole number; allowed: " + range.describe(leaf));
  if (!range.contains(double(n)))
    fail(key, "is out of range; allowed: " + range.describe(leaf));
  record(key, n);
  return n;
}

std::vector<double> Scene::numbers(const std::string& key,
                                   std::optional<std::vector<double>> fallback,
                                   const Range& range)
{
  std::string leaf = key.substr(key.rfind('.') + 1);
  auto node = lookup(key);
  std::vector<double> xs;
  if (!node)
  {
    if (!fallback)
      fail_missing(key, "expected a list of numbers, each "
                            + range.describe(leaf));
    xs = *fallback;
  }
  else if (auto arr = node.as_array())
  {
    for (auto&& item : *arr)
    {
      if (!(item.is_floating_point() or item.is_integer()))
        fail(key, "is not a list of numbers; each entry must satisfy "
                      + range.describe(leaf));
      xs.push_back(*item.value<double>());
    }
  }
  else
    fail(key, "is not a list of numbers (write [a, b, ...]); each entry must "
              "satisfy "
                  + range.describe(leaf));
  for (double x : xs)
    if (!range.contains(x))
      fail(key, "has the entry " + format_number(x)
                    + " out of range; allowed: " + range.describe(leaf));
  toml::array arr;
  for (double x : xs)
    arr.push_back(x);
  record(key, std::move(arr));
  return xs;
}

std::string Scene::choice(const std::string& key,
                          std::optional<std::string> fallback,
                          const std::vector<std::string>& allowed)
{
  std::string list;
  for (auto& a : allowed)
    list += (list.empty() ? "\"" : ", \"") + a + "\"";
  auto node = lookup(key);
  std::string s;
  if (!node)
  {
    if (!fallback)
      fail_missing(key, "allowed: " + list);
    s = *fallback;
  }
  else if (node.is_string())
    s = *node.value<std::string>();
  else
    fail(key, "is not a string; allowed: " + list);
  if (std::find(allowed.begin(), allowed.end(), s) == allowed.end())
    fail(key, "is not a known name; allowed: " + list);
  record(key, s);
  return s;
}

std::string Scene::text(const std::string& key,
                        std::optional<std::string> fallback)
{
  auto node = lookup(key);
  std::string s;
  if (!node)
  {
    if (!fallback)
      fail_missing(key, "expected a string");
    s = *fallback;
  }
  else if (node.is_string())
    s = *node.value<std::string>();
  else
    fail(key, "is not a string");
  record(key, s);
  return s;
}

bool Scene::flag(const std::string& key, std::optional<bool> fallback)
{
  auto node = lookup(key);
  bool b;
  if (!node)
  {
    if (!fallback)
      fail_missing(key, "expected true or false");
    b = *fallback;
  }
  else if (node.is_boolean())
    b = *node.value<bool>();
  else
    fail(key, "is not a boolean; allowed: true, false");
  record(key, b);
  return b;
}

std::vector<std::string> Scene::ignore(const std::vector<std::string>& prefixes)
{
  std::vector<std::string> leaves, ignored;
  collect_leaves(_table, "", leaves);
  for (auto& key : leaves)
    for (auto& p : prefixes)
      if (!_used.count(key) and (key == p or key.rfind(p + ".", 0) == 0))
      {
        if (_ignored.insert(key).second)
          ignored.push_back(key);
        break;
      }
  return ignored;
}

void Scene::check_no_unknown_keys() const
{
  std::vector<std::string> leaves;
  collect_leaves(_table, "", leaves);
  for (auto& key : leaves)
  {
    if (_used.count(key) or _ignored.count(key))
      continue;
    std::string best;
    std::size_t best_d = std::numeric_limits<std::size_t>::max();
    for (auto& known : _used)
    {
      std::size_t d = edit_distance(key, known);
      if (d < best_d)
        best_d = d, best = known;
    }
    std::string hint = (!best.empty() and best_d <= 4)
                           ? "did you mean '" + best + "'?"
                           : "remove it or check the spelling";
    throw SceneError(_file + ": key '" + key + "' = " + value_text(key)
                     + ": is not a key this scene uses; " + hint);
  }
}

std::string Scene::resolved_text() const
{
  std::ostringstream s;
  s << "# Fully resolved scene (every default filled in), written by liquepipe\n"
    << "# from " << _file << ". Run it again with: liquepipe <command> "
    << "scene.toml\n\n"
    << _resolved << "\n";
  return s.str();
}

std::string read_scene_name(Scene& scene)
{
  std::string name = scene.text("scene.name", std::nullopt);
  if (name.empty() or name.find('/') != std::string::npos)
    scene.fail("scene.name", "must be a non-empty name without '/' (it names "
                             "the results directory)");
  scene.text("scene.description", "");
  scene.text("scene.source", "");
  return name;
}

} // namespace liquepipe::io
