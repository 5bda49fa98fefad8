// Reader of ASCII Gmsh MSH 4.1 files: nodes, P1 triangles, lines of physical curve groups.
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cosim/core/errors.hpp"
#include "cosim/core/input_file.hpp"
#include "cosim/fem/mesh.hpp"

namespace cosim::fem {

namespace {

// Whitespace-separated tokens with the line they came from, for messages.
class Tokens {
 public:
  // A regular file of at most 1 GiB (a FIFO or /dev/zero would never end).
  Tokens(const std::string& path)
      : path_(path), bytes_(check_input_file(path, std::size_t(1) << 30, "mesh file")), in_(path) {
    if (!in_) throw InputError(path + ": cannot open the mesh file");
  }
  bool next(std::string& token) {
    while (!(line_stream_ >> token)) {
      std::string line;
      if (!std::getline(in_, line)) return false;
      ++line_;
      line_stream_.clear();
      line_stream_.str(line);
    }
    return true;
  }
  std::string word(const char* what) {
    std::string token;
    if (!next(token)) fail(std::string("file ends where ") + what + " was expected");
    return token;
  }
  long long integer(const char* what) {
    const std::string token = word(what);
    try {
      std::size_t used = 0;
      const long long value = std::stoll(token, &used);
      if (used == token.size()) return value;
    } catch (const std::exception&) {
    }
    fail(std::string("expected an integer (") + what + "), found '" + token + "'");
  }
  // A count of items that follow: at least 0, and no more than the file could hold (each item
  // takes at least two characters), so that a garbled count fails here, not in an allocation.
  long long count(const char* what) {
    const long long value = integer(what);
    if (value < 0 || value > (long long)(bytes_ / 2))
      fail(std::string(what) + " is " + std::to_string(value) + ": not a count this " +
           std::to_string(bytes_) + "-byte file can hold");
    return value;
  }
  double real(const char* what) {
    const std::string token = word(what);
    try {
      std::size_t used = 0;
      const double value = std::stod(token, &used);
      if (used == token.size()) return value;
    } catch (const std::exception&) {
    }
    fail(std::string("expected a number (") + what + "), found '" + token + "'");
  }
  // The rest of the current line (for quoted physical names).
  std::string rest_of_line() {
    std::string rest;
    std::getline(line_stream_, rest);
    return rest;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(path_ + ":" + std::to_string(line_) + ": " + what);
  }

 private:
  std::string path_;
  std::size_t bytes_ = 0;
  std::ifstream in_;
  std::istringstream line_stream_;
  long line_ = 0;
};

void expect_end(Tokens& tokens, const std::string& section) {
  const std::string end = tokens.word(("$End" + section).c_str());
  if (end != "$End" + section) tokens.fail("expected $End" + section + ", found '" + end + "'");
}

}  // namespace

TriangleMesh read_msh41(const std::string& path) {
  Tokens tokens(path);
  std::map<std::pair<int, long long>, std::string> physical_names;  // (dim, tag) -> name
  std::map<long long, std::vector<long long>> curve_physicals;      // curve entity -> tags
  std::map<long long, std::uint32_t> node_index;                    // node tag -> index
  std::vector<std::size_t> node_tags, triangle_tags;
  std::vector<double> x, y;
  std::vector<long long> triangle_node_tags;
  std::map<std::string, std::vector<long long>> group_line_tags;  // group -> node tag pairs
  bool have_format = false, have_nodes = false, have_elements = false;

  std::string section;
  while (tokens.next(section)) {
    if (section == "$MeshFormat") {
      const std::string version = tokens.word("the format version");
      const long long file_type = tokens.integer("the file type");
      tokens.integer("the data size");
      if (version != "4.1")
        tokens.fail("MSH format version " + version +
                    " is not supported (need 4.1: gmsh -format msh41)");
      if (file_type != 0)
        tokens.fail("binary MSH files are not supported (need ASCII: gmsh -save_all 0 -bin 0)");
      expect_end(tokens, "MeshFormat");
      have_format = true;
    } else if (section == "$PhysicalNames") {
      const long long count = tokens.count("the number of physical names");
      for (long long i = 0; i < count; ++i) {
        const int dim = int(tokens.integer("a physical group dimension"));
        const long long tag = tokens.integer("a physical group tag");
        std::string rest = tokens.rest_of_line();
        const auto open = rest.find('"'), close = rest.rfind('"');
        if (open == std::string::npos || close == open) tokens.fail("physical name not in quotes");
        physical_names[{dim, tag}] = rest.substr(open + 1, close - open - 1);
      }
      expect_end(tokens, "PhysicalNames");
    } else if (section == "$Entities") {
      long long counts[4];
      for (auto& c : counts) c = tokens.count("an entity count");
      for (int dim = 0; dim < 4; ++dim)
        for (long long e = 0; e < counts[dim]; ++e) {
          const long long tag = tokens.integer("an entity tag");
          for (int k = 0; k < (dim == 0 ? 3 : 6); ++k) tokens.real("an entity bounding box");
          const long long physicals = tokens.count("the number of physical tags");
          for (long long p = 0; p < physicals; ++p) {
            const long long physical = tokens.integer("a physical tag");
            if (dim == 1) curve_physicals[tag].push_back(physical < 0 ? -physical : physical);
          }
          if (dim > 0) {
            const long long bounding = tokens.count("the number of bounding entities");
            for (long long b = 0; b < bounding; ++b) tokens.integer("a bounding entity tag");
          }
        }
      expect_end(tokens, "Entities");
    } else if (section == "$Nodes") {
      const long long blocks = tokens.count("the number of node blocks");
      tokens.count("the number of nodes");
      tokens.integer("the minimum node tag");
      tokens.integer("the maximum node tag");
      for (long long b = 0; b < blocks; ++b) {
        tokens.integer("a node block dimension");
        tokens.integer("a node block entity tag");
        const long long parametric = tokens.integer("the parametric flag");
        const long long count = tokens.count("the number of nodes in a block");
        if (parametric != 0) tokens.fail("parametric nodes are not supported");
        std::vector<long long> tags(count);
        for (auto& tag : tags) tag = tokens.integer("a node tag");
        for (long long tag : tags) {
          if (!node_index.emplace(tag, std::uint32_t(x.size())).second)
            tokens.fail("node " + std::to_string(tag) + " is defined twice");
          x.push_back(tokens.real("a node x"));
          y.push_back(tokens.real("a node y"));
          if (tokens.real("a node z") != 0.0)
            tokens.fail("node " + std::to_string(tag) +
                        " has z != 0: the tool mesh must be planar");
          node_tags.push_back(std::size_t(tag));
        }
      }
      expect_end(tokens, "Nodes");
      have_nodes = true;
    } else if (section == "$Elements") {
      const long long blocks = tokens.count("the number of element blocks");
      tokens.count("the number of elements");
      tokens.integer("the minimum element tag");
      tokens.integer("the maximum element tag");
      for (long long b = 0; b < blocks; ++b) {
        const long long dim = tokens.integer("an element block dimension");
        const long long entity = tokens.integer("an element block entity tag");
        const long long type = tokens.integer("an element type");
        const long long count = tokens.count("the number of elements in a block");
        const int per = type == 1 ? 2 : type == 2 ? 3 : type == 15 ? 1 : 0;
        if (per == 0)
          tokens.fail("element type " + std::to_string(type) +
                      " is not supported (only 3-node triangles, 2-node lines and points: "
                      "first-order P1 meshes)");
        for (long long e = 0; e < count; ++e) {
          const long long tag = tokens.integer("an element tag");
          long long v[3];
          for (int k = 0; k < per; ++k) v[k] = tokens.integer("an element node tag");
          if (type == 2) {
            triangle_tags.push_back(std::size_t(tag));
            triangle_node_tags.insert(triangle_node_tags.end(), v, v + 3);
          } else if (type == 1 && dim == 1) {
            const auto it = curve_physicals.find(entity);
            if (it == curve_physicals.end()) continue;  // a line in no group
            for (long long physical : it->second) {
              const auto name = physical_names.find({1, physical});
              const std::string group =
                  name != physical_names.end() ? name->second : std::to_string(physical);
              group_line_tags[group].insert(group_line_tags[group].end(), v, v + 2);
            }
          }
        }
      }
      expect_end(tokens, "Elements");
      have_elements = true;
    } else if (section.size() > 1 && section[0] == '$') {
      // Another section ($Periodic, $NodeData, ...): skip to its end.
      const std::string end = "$End" + section.substr(1);
      std::string token;
      while (tokens.next(token) && token != end) {
      }
    } else {
      tokens.fail("expected a section ($MeshFormat, $Nodes, ...), found '" + section + "'");
    }
  }
  if (!have_format) throw InputError(path + ": not a Gmsh mesh (no $MeshFormat section)");
  if (!have_nodes || !have_elements)
    throw InputError(path + ": mesh has no " + std::string(have_nodes ? "$Elements" : "$Nodes") +
                     " section");

  auto index_of = [&](long long tag, const std::string& where) {
    const auto it = node_index.find(tag);
    if (it == node_index.end())
      throw InputError(path + ": " + where + " refers to node " + std::to_string(tag) +
                       ", which is not defined");
    return it->second;
  };
  std::vector<std::uint32_t> triangles(triangle_node_tags.size());
  for (std::size_t k = 0; k < triangles.size(); ++k)
    triangles[k] =
        index_of(triangle_node_tags[k], "triangle element " + std::to_string(triangle_tags[k / 3]));
  std::vector<std::string> group_names;
  std::vector<std::vector<std::uint32_t>> group_edges;
  for (const auto& [name, tags] : group_line_tags) {
    group_names.push_back(name);
    auto& edges = group_edges.emplace_back();
    for (long long tag : tags) edges.push_back(index_of(tag, "a line of group '" + name + "'"));
  }
  return make_mesh(path, std::move(x), std::move(y), std::move(triangles), std::move(group_names),
                   group_edges, triangle_tags, node_tags);
}

}  // namespace cosim::fem
