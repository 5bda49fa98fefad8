// VTK XML writers (.vtu for triangle meshes and point clouds, ASCII or base64 binary; .pvd
// time series).
#include "cosim/io/vtk_writer.hpp"

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <type_traits>
#include <utility>

#include "cosim/core/errors.hpp"
#include "cosim/io/atomic_file.hpp"

namespace cosim::io {

namespace {

std::string xml_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

void check_fields(const std::vector<PointField>& fields, std::size_t points) {
  for (const auto& field : fields) {
    const int c = field.components;
    if (c != 1 && c != 2 && c != 3 && c != 4 && c != 9)
      throw InternalError("VTK field '" + field.name + "' has " + std::to_string(c) +
                          " components; allowed: 1, 2, 3, 4, 9");
    if (field.values.size() != std::size_t(c) * points)
      throw InternalError("VTK field '" + field.name + "' has " +
                          std::to_string(field.values.size()) + " values for " +
                          std::to_string(points) + " points of " + std::to_string(c) +
                          " components");
    if (field.unit.empty())
      throw InternalError("VTK field '" + field.name + "' has no unit (use \"1\")");
  }
}

// Base64 of `bytes` (RFC 4648, with padding), for VTK's "binary" arrays.
std::string base64(const std::vector<unsigned char>& bytes) {
  static const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned a = bytes[i], b = i + 1 < bytes.size() ? bytes[i + 1] : 0u,
                   c = i + 2 < bytes.size() ? bytes[i + 2] : 0u;
    const unsigned word = (a << 16) | (b << 8) | c;
    out += alphabet[(word >> 18) & 63];
    out += alphabet[(word >> 12) & 63];
    out += i + 1 < bytes.size() ? alphabet[(word >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? alphabet[word & 63] : '=';
  }
  return out;
}

// One DataArray's values, written as text or as base64 of a UInt64 byte count and the values
// in little-endian binary (the VTK XML "binary" format, header_type UInt64, not compressed).
class ArrayWriter {
 public:
  ArrayWriter(std::FILE* f, VtkEncoding encoding) : f_(f), encoding_(encoding) {}
  const char* real_type() const {
    return encoding_ == VtkEncoding::binary_float32 ? "Float32" : "Float64";
  }
  const char* format() const { return encoding_ == VtkEncoding::ascii ? "ascii" : "binary"; }
  template <class T>
  void values(const std::vector<T>& data) {
    if (encoding_ == VtkEncoding::ascii) {
      for (std::size_t i = 0; i < data.size(); ++i) {
        if constexpr (std::is_floating_point_v<T>)
          std::fprintf(f_, "%.17g\n", double(data[i]));
        else
          std::fprintf(f_, "%lld\n", static_cast<long long>(data[i]));
      }
      return;
    }
    const std::uint64_t size = data.size() * sizeof(T);
    std::vector<unsigned char> bytes(sizeof size + size);
    std::memcpy(bytes.data(), &size, sizeof size);  // x86-64 and aarch64: little-endian
    if (size) std::memcpy(bytes.data() + sizeof size, data.data(), size);
    std::fprintf(f_, "%s\n", base64(bytes).c_str());
  }
  // Reals in the encoding's precision.
  void reals(const std::vector<double>& data) {
    if (encoding_ == VtkEncoding::binary_float32)
      values(std::vector<float>(data.begin(), data.end()));
    else
      values(data);
  }

 private:
  std::FILE* f_;
  VtkEncoding encoding_;
};

void write_points(std::FILE* f, ArrayWriter& w, std::span<const double> x,
                  std::span<const double> y) {
  std::fprintf(f,
               "      <Points>\n        <DataArray type=\"%s\" Name=\"Points [m]\" "
               "NumberOfComponents=\"3\" format=\"%s\">\n",
               w.real_type(), w.format());
  std::vector<double> xyz(3 * x.size(), 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) xyz[3 * i] = x[i], xyz[3 * i + 1] = y[i];
  w.reals(xyz);
  std::fprintf(f, "        </DataArray>\n      </Points>\n");
}

void write_point_data(std::FILE* f, ArrayWriter& w, const std::vector<PointField>& fields,
                      std::size_t points) {
  std::fprintf(f, "      <PointData>\n");
  for (const auto& field : fields) {
    const int stored = field.components == 2 ? 3 : field.components;
    std::fprintf(f,
                 "        <DataArray type=\"%s\" Name=\"%s [%s]\" NumberOfComponents=\"%d\" "
                 "format=\"%s\">\n",
                 w.real_type(), xml_escape(field.name).c_str(), xml_escape(field.unit).c_str(),
                 stored, w.format());
    std::vector<double> data(points * std::size_t(stored), 0.0);
    for (std::size_t i = 0; i < points; ++i)
      for (int c = 0; c < field.components; ++c)
        data[i * std::size_t(stored) + std::size_t(c)] = field.values[i * field.components + c];
    w.reals(data);
    std::fprintf(f, "        </DataArray>\n");
  }
  std::fprintf(f, "      </PointData>\n");
}

// Cells given as `per_cell` point indices each, all of VTK type `cell_type`.
void write_unstructured(const std::string& path, std::span<const double> x,
                        std::span<const double> y, std::span<const std::uint32_t> connectivity,
                        int per_cell, int cell_type, const std::vector<PointField>& fields,
                        VtkEncoding encoding) {
  if (x.size() != y.size())
    throw InternalError("VTK output " + path + ": x and y differ in length");
  const std::size_t points = x.size();
  const std::size_t cells = connectivity.size() / per_cell;
  for (std::uint32_t index : connectivity)
    if (index >= points)
      throw InternalError("VTK output " + path + ": cell refers to point " + std::to_string(index) +
                          " of " + std::to_string(points));
  check_fields(fields, points);
  AtomicFile file(path);
  std::FILE* f = file.get();
  ArrayWriter w(f, encoding);
  std::fprintf(f,
               "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
               "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n"
               "    <Piece NumberOfPoints=\"%zu\" NumberOfCells=\"%zu\">\n",
               points, cells);
  write_points(f, w, x, y);
  write_point_data(f, w, fields, points);
  std::vector<std::int64_t> indices(connectivity.begin(), connectivity.end()), offsets(cells);
  for (std::size_t c = 0; c < cells; ++c) offsets[c] = std::int64_t((c + 1) * per_cell);
  std::fprintf(f,
               "      <Cells>\n        <DataArray type=\"Int64\" Name=\"connectivity\" "
               "format=\"%s\">\n",
               w.format());
  w.values(indices);
  std::fprintf(f,
               "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" "
               "format=\"%s\">\n",
               w.format());
  w.values(offsets);
  std::fprintf(f,
               "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" "
               "format=\"%s\">\n",
               w.format());
  w.values(std::vector<std::uint8_t>(cells, std::uint8_t(cell_type)));
  std::fprintf(f,
               "        </DataArray>\n      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n"
               "</VTKFile>\n");
  file.commit();
}

constexpr int vtk_vertex = 1;
constexpr int vtk_triangle = 5;

}  // namespace

void write_triangle_mesh_vtu(const std::string& path, std::span<const double> x,
                             std::span<const double> y, std::span<const std::uint32_t> triangles,
                             const std::vector<PointField>& fields) {
  if (triangles.size() % 3 != 0)
    throw InternalError("VTK output " + path + ": triangle index count not a multiple of 3");
  write_unstructured(path, x, y, triangles, 3, vtk_triangle, fields, VtkEncoding::ascii);
}

void write_point_cloud_vtu(const std::string& path, std::span<const double> x,
                           std::span<const double> y, const std::vector<PointField>& fields,
                           VtkEncoding encoding) {
  std::vector<std::uint32_t> vertices(x.size());
  for (std::size_t i = 0; i < vertices.size(); ++i) vertices[i] = std::uint32_t(i);
  write_unstructured(path, x, y, vertices, 1, vtk_vertex, fields, encoding);
}

PvdSeries::PvdSeries(std::string path) : path_(std::move(path)) {}

void PvdSeries::add(double time, const std::string& relative_file) {
  frames_.push_back({time, relative_file});
  AtomicFile file(path_);
  std::FILE* f = file.get();
  std::fprintf(f,
               "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\">\n"
               "  <Collection>\n");
  for (const auto& frame : frames_)
    std::fprintf(f, "    <DataSet timestep=\"%.17g\" part=\"0\" file=\"%s\"/>\n", frame.time,
                 xml_escape(frame.file).c_str());
  std::fprintf(f, "  </Collection>\n</VTKFile>\n");
  file.commit();
}

}  // namespace cosim::io
