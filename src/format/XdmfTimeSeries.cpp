#include "format/XdmfTimeSeries.h"
#include "format/Results.h"

#include <algorithm>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <pugixml.hpp>

namespace fs = std::filesystem;

namespace liquepipe::io
{

namespace
{
/// The mesh grid an xi:include of dolfinx refers to: its xpointer is
/// xpointer(/Xdmf/Domain/Grid[...]/*[self::Topology or self::Geometry]),
/// an XPath that pugixml evaluates; the grid is the parent of the nodes.
pugi::xml_node referenced_grid(const pugi::xml_document& doc, const std::string& xpointer)
{
  const std::string head = "xpointer(";
  if (xpointer.rfind(head, 0) != 0 or xpointer.back() != ')')
    return {};
  try
  {
    const std::string expr = xpointer.substr(head.size(), xpointer.size() - head.size() - 1);
    pugi::xpath_node_set nodes = doc.select_nodes(expr.c_str());
    return nodes.empty() ? pugi::xml_node() : nodes.first().node().parent();
  }
  catch (const pugi::xpath_exception&)
  {
    return {};
  }
}

int merge_on_root(const fs::path& xdmf, const XdmfEarlierSteps* earlier)
{
  // A run that stopped before its first output: dolfinx created the HDF5
  // file but wrote no XDMF. The HDF5 file holds nothing then; it is removed
  // rather than left behind without its XDMF.
  if (!earlier and !fs::exists(xdmf))
  {
    fs::path h5 = xdmf;
    std::error_code ignored;
    fs::remove(h5.replace_extension(".h5"), ignored);
    return 0;
  }
  pugi::xml_document doc;
  if (!doc.load_file(xdmf.c_str()))
    throw std::runtime_error("cannot read the XDMF file '" + xdmf.string()
                             + "' written by this run");
  pugi::xml_node domain = doc.child("Xdmf").child("Domain");
  std::vector<pugi::xml_node> meshes, series;
  for (pugi::xml_node g : domain.children("Grid"))
  {
    const std::string type = g.attribute("GridType").as_string();
    if (type == "Collection"
        and std::string(g.attribute("CollectionType").as_string()) == "Temporal")
      series.push_back(g);
    else if (g.child("Topology"))
      meshes.push_back(g);
  }
  if (series.empty() and !earlier and !fs::exists(nodal_side_file(xdmf)))
    return 0;

  // Output times in the order written, with the mesh and the attributes of
  // each (a function's grid at a time: a Time value, an xi:include of its
  // mesh, its Attribute).
  struct Step
  {
    std::string time;
    pugi::xml_node mesh;
    std::vector<pugi::xml_node> attributes;
  };
  std::vector<Step> steps;
  std::map<std::string, std::size_t> index;
  for (pugi::xml_node s : series)
    for (pugi::xml_node g : s.children("Grid"))
    {
      const std::string t = g.child("Time").attribute("Value").as_string();
      const pugi::xml_node mesh = referenced_grid(
          doc, g.child("xi:include").attribute("xpointer").as_string());
      auto [it, fresh] = index.try_emplace(t, steps.size());
      if (fresh)
        steps.push_back({t, mesh, {}});
      Step& step = steps[it->second];
      if (!mesh or step.mesh != mesh)
        throw std::runtime_error("XDMF file '" + xdmf.string() + "': the functions at t = "
                                 + t + " do not refer to one mesh grid");
      for (pugi::xml_node a : g.children("Attribute"))
        step.attributes.push_back(a);
    }

  // Attributes written beside dolfinx's (pipe/FieldsFile: the P2 fields
  // as nodal values), per mesh grid name and time.
  const fs::path side = nodal_side_file(xdmf);
  pugi::xml_document nodal;
  if (fs::exists(side))
  {
    if (!nodal.load_file(side.c_str()))
      throw std::runtime_error("cannot read '" + side.string() + "' written by this run");
    for (pugi::xml_node g : nodal.child("Nodal").children("Grid"))
    {
      const std::string name = g.attribute("Mesh").as_string();
      const double t = g.attribute("Time").as_double();
      auto mesh = std::find_if(meshes.begin(), meshes.end(), [&](pugi::xml_node m)
                               { return name == m.attribute("Name").as_string(); });
      if (mesh == meshes.end())
        throw std::runtime_error("'" + side.string() + "': no mesh grid '" + name + "'");
      auto step = std::find_if(steps.begin(), steps.end(), [&](const Step& s)
                               { return s.mesh == *mesh and std::stod(s.time) == t; });
      if (step == steps.end())
      {
        steps.push_back({g.attribute("Time").as_string(), *mesh, {}});
        step = std::prev(steps.end());
      }
      for (pugi::xml_node a : g.children("Attribute"))
        step->attributes.push_back(a);
    }
  }

  pugi::xml_document out;
  for (pugi::xml_node n : doc.children())
    if (n.type() != pugi::node_element)
      out.append_copy(n);
  pugi::xml_node root = out.append_child("Xdmf");
  for (pugi::xml_attribute a : doc.child("Xdmf").attributes())
    root.append_copy(a);
  pugi::xml_node out_domain = root.append_child("Domain");
  // Mesh grids no function refers to stay as they are.
  for (pugi::xml_node g : meshes)
    if (std::none_of(steps.begin(), steps.end(),
                     [&](const Step& s) { return s.mesh == g; }))
      out_domain.append_copy(g);
  pugi::xml_node collection = out_domain.append_child("Grid");
  collection.append_attribute("Name") = "fields";
  collection.append_attribute("GridType") = "Collection";
  collection.append_attribute("CollectionType") = "Temporal";
  int earlier_steps = 0;
  pugi::xml_document old;
  if (earlier and fs::exists(earlier->file))
  {
    if (!old.load_file(earlier->file.c_str()))
      throw std::runtime_error("cannot read the earlier run's '"
                               + earlier->file.string() + "'");
    for (pugi::xpath_node n : old.select_nodes("//Grid[@GridType='Uniform'][Time]"))
    {
      const double t = n.node().child("Time").attribute("Value").as_double();
      if (t > earlier->until * (1 + 1e-12) + 1e-300)
        continue;
      pugi::xml_node g = collection.append_copy(n.node());
      for (pugi::xpath_node d : g.select_nodes(".//DataItem"))
      {
        std::string text = d.node().text().as_string();
        if (text.rfind(earlier->h5_from + ":", 0) == 0)
          d.node().text() = (earlier->h5_to + text.substr(earlier->h5_from.size())).c_str();
      }
      ++earlier_steps;
    }
  }
  for (const Step& s : steps)
  {
    pugi::xml_node g = collection.append_child("Grid");
    g.append_attribute("Name") = ("t=" + s.time).c_str();
    g.append_attribute("GridType") = "Uniform";
    g.append_copy(s.mesh.child("Topology"));
    g.append_copy(s.mesh.child("Geometry"));
    g.append_child("Time").append_attribute("Value") = s.time.c_str();
    for (pugi::xml_node a : s.attributes)
      g.append_copy(a);
  }
  const fs::path tmp = xdmf.string() + ".tmp";
  if (!out.save_file(tmp.c_str(), "  "))
    throw std::runtime_error("cannot write '" + tmp.string() + "'");
  fs::rename(tmp, xdmf);
  if (fs::exists(side))
    fs::remove(side);
  return earlier_steps + int(steps.size());
}
} // namespace

fs::path nodal_side_file(const fs::path& xdmf) { return xdmf.string() + ".nodal"; }

int merge_xdmf_time_series(MPI_Comm comm, const fs::path& xdmf,
                           const XdmfEarlierSteps* earlier)
{
  int rank;
  MPI_Comm_rank(comm, &rank);
  int n = 0;
  std::string error;
  if (rank == 0)
  {
    try
    {
      n = merge_on_root(xdmf, earlier);
    }
    catch (const std::exception& e)
    {
      error = e.what();
      n = -1;
    }
  }
  MPI_Bcast(&n, 1, MPI_INT, 0, comm);
  if (n < 0)
    logger()->warn("{}; the file is kept as dolfinx wrote it (one block per field "
                   "in ParaView)",
                   error);
  return n;
}

} // namespace liquepipe::io
