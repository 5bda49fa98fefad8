// VTK XML output for ParaView: an unstructured triangle mesh (.vtu), a point cloud of particles
// (.vtu with one vertex cell per point), both with point data, and a time series (.pvd).
//
//   std::vector<cosim::io::PointField> fields = {{"temperature", "K", 1, temperature}};
//   cosim::io::write_triangle_mesh_vtu(out / "tool_0007.vtu", x, y, triangles, fields);
//   series.add(t, "tool_0007.vtu");   // cosim::io::PvdSeries series(out / "tool.pvd");
//
// Files are XML (readable by any XML parser and by ParaView), their arrays ASCII or, for large
// particle frames, VTK's "binary" format (base64 of a UInt64 byte count and the little-endian
// values, not compressed); coordinates in m, 2D points written with z = 0. Field names carry
// their unit in the file ("temperature [K]").
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace cosim::io {

// A field given at every point: `components` values per point, point after point
// (values.size() == components * point count). 2-component vectors are written as 3-component
// ones with a zero z, so ParaView shows them as vectors. components: 1, 2, 3, 4 or 9.
struct PointField {
  std::string name;  // e.g. "temperature"
  std::string unit;  // e.g. "K"; "1" when dimensionless
  int components = 1;
  std::span<const double> values;
};

// A triangle mesh: points (x[i], y[i]) [m], triangles as 3 point indices each (0-based).
// Throws cosim::InternalError for inconsistent sizes or an index out of range, cosim::InputError
// when the file cannot be written.
void write_triangle_mesh_vtu(const std::string& path, std::span<const double> x,
                             std::span<const double> y, std::span<const std::uint32_t> triangles,
                             const std::vector<PointField>& fields);

// How the arrays are written: ASCII text (%.17g, exact), or base64 binary with the reals in
// single precision (7 digits, a quarter of the ASCII size; for particle frames).
enum class VtkEncoding { ascii, binary_float32 };

// A point cloud (particles): points (x[i], y[i]) [m], each its own VTK_VERTEX cell.
void write_point_cloud_vtu(const std::string& path, std::span<const double> x,
                           std::span<const double> y, const std::vector<PointField>& fields,
                           VtkEncoding encoding = VtkEncoding::ascii);

// A .pvd collection: one entry per frame (time [s], file name relative to the .pvd's folder).
// The file is rewritten after every add(), so it is complete whenever a run stops.
class PvdSeries {
 public:
  explicit PvdSeries(std::string path);
  void add(double time, const std::string& relative_file);
  std::size_t frame_count() const noexcept { return frames_.size(); }

 private:
  struct Frame {
    double time;
    std::string file;
  };
  std::string path_;
  std::vector<Frame> frames_;
};

}  // namespace cosim::io
