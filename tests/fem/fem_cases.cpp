// Test helper for the FEM verification cases (see fem_cases.hpp).
#include "fem_cases.hpp"

#include <omp.h>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>

#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/fem/thermal_solver.hpp"
#include "cosim/fem/tool_mesh.hpp"

namespace cosim::fem::testing {

namespace {
// These cases are small (a few hundred nodes): on a shared 2-core machine an OpenMP barrier per
// loop costs more than the loop (measured here: 300 us against 5 us per explicit step under
// load), so the FEM tests run the CPU backend on one thread unless OMP_NUM_THREADS says otherwise.
const bool serial_by_default = [] {
  if (std::getenv("OMP_NUM_THREADS") == nullptr) omp_set_num_threads(1);
  return true;
}();

// Dunavant's 7-point rule on a triangle, exact for polynomials of degree 5: barycentric
// coordinates and weights (summing to 1).
constexpr double a1 = 0.059715871789770, b1 = 0.470142064105115, w1 = 0.132394152788506;
constexpr double a2 = 0.797426985353087, b2 = 0.101286507323456, w2 = 0.125939180544827;
constexpr double quadrature_points[7][3] = {{1.0 / 3, 1.0 / 3, 1.0 / 3},
                                            {a1, b1, b1},
                                            {b1, a1, b1},
                                            {b1, b1, a1},
                                            {a2, b2, b2},
                                            {b2, a2, b2},
                                            {b2, b2, a2}};
constexpr double quadrature_weights[7] = {0.225, w1, w1, w1, w2, w2, w2};

double triangle_area(const TriangleMesh& mesh, const std::uint32_t* v) {
  return 0.5 * ((mesh.x[v[1]] - mesh.x[v[0]]) * (mesh.y[v[2]] - mesh.y[v[0]]) -
                (mesh.x[v[2]] - mesh.x[v[0]]) * (mesh.y[v[1]] - mesh.y[v[0]]));
}
}  // namespace

Case make_case(TriangleMesh mesh, const ThermalMaterial& material,
               const std::vector<std::string>& dirichlet, double dirichlet_temperature,
               const std::vector<std::string>& contact, const std::vector<std::string>& convection,
               double coefficient, double ambient) {
  Case c;
  c.mesh = std::move(mesh);
  std::vector<int> dirichlet_groups, contact_groups;
  for (const auto& name : dirichlet) dirichlet_groups.push_back(c.mesh.require_group(name));
  for (const auto& name : contact) contact_groups.push_back(c.mesh.require_group(name));
  std::vector<ConvectionFace> faces;
  for (const auto& name : convection)
    faces.push_back({c.mesh.require_group(name), coefficient, ambient});
  c.system = assemble(c.mesh, material, dirichlet_groups, dirichlet_temperature, faces);
  c.interface = make_interface(c.mesh, c.system.pattern, contact_groups);
  return c;
}

double explicit_bound(const Case& c, const coupling::WorkpieceToTool& data) {
  const TimeOptions probe{TimeScheme::forward_euler, MassMatrix::lumped, LinearSolverKind::cg,
                          1e-300};
  ThermalSolver solver(Backend::cpu(), c.mesh, c.system, c.interface, probe, 300);
  solver.set_interface_data(data);
  return solver.explicit_stability_bound();
}

double l2_error(const TriangleMesh& mesh, const std::vector<double>& nodal, const Field& exact) {
  double sum = 0;
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const std::uint32_t* v = &mesh.triangles[3 * t];
    const double area = triangle_area(mesh, v);
    for (int q = 0; q < 7; ++q) {
      double x = 0, y = 0, value = 0;
      for (int k = 0; k < 3; ++k) {
        x += quadrature_points[q][k] * mesh.x[v[k]];
        y += quadrature_points[q][k] * mesh.y[v[k]];
        value += quadrature_points[q][k] * nodal[v[k]];
      }
      const double e = value - exact(x, y);
      sum += quadrature_weights[q] * area * e * e;
    }
  }
  return std::sqrt(sum);
}

std::vector<double> l2_projection(const Case& c, const Field& f, double boundary_value) {
  const auto& s = c.system;
  const std::size_t n = c.mesh.node_count();
  // Load int f phi_i by the same degree-5 rule, assembled per triangle.
  std::vector<double> load(n, 0.0);  // int f phi_i
  double area_sum = 0;
  for (std::size_t t = 0; t < c.mesh.triangle_count(); ++t) {
    const std::uint32_t* v = &c.mesh.triangles[3 * t];
    const double area = triangle_area(c.mesh, v);
    area_sum += area;
    for (int q = 0; q < 7; ++q) {
      double x = 0, y = 0;
      for (int k = 0; k < 3; ++k) {
        x += quadrature_points[q][k] * c.mesh.x[v[k]];
        y += quadrature_points[q][k] * c.mesh.y[v[k]];
      }
      const double fq = f(x, y);
      for (int k = 0; k < 3; ++k)
        load[v[k]] += quadrature_weights[q] * area * fq * quadrature_points[q][k];
    }
  }
  // The assembled M carries rho cp: divide it out (total mass / total area).
  double mass_sum = 0;
  for (double m : s.lumped_mass) mass_sum += m;
  const double capacity = mass_sum / area_sum;
  std::vector<int> free_index(n, -1);
  int free_count = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (!s.dirichlet[i]) free_index[i] = free_count++;
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::VectorXd rhs(free_count);
  for (std::size_t i = 0; i < n; ++i) {
    if (free_index[i] < 0) continue;
    rhs[free_index[i]] = load[i];
    for (std::int32_t k = s.pattern.row_start[i]; k < s.pattern.row_start[i + 1]; ++k) {
      const std::size_t j = std::size_t(s.pattern.column[k]);
      const double m = s.consistent_mass[k] / capacity;
      if (free_index[j] >= 0)
        entries.emplace_back(free_index[i], free_index[j], m);
      else
        rhs[free_index[i]] -= m * boundary_value;
    }
  }
  Eigen::SparseMatrix<double> mass(free_count, free_count);
  mass.setFromTriplets(entries.begin(), entries.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(mass);
  const Eigen::VectorXd u = ldlt.solve(rhs);
  std::vector<double> out(n, boundary_value);
  for (std::size_t i = 0; i < n; ++i)
    if (free_index[i] >= 0) out[i] = u[free_index[i]];
  return out;
}

std::optional<TriangleMesh> paper_tool_mesh() {
  ToolGeometry g;
  g.clearance_angle = 11 * std::numbers::pi / 180;
  g.mesh_size_edge = 3.5e-6;
  g.mesh_size_far = 20.5e-6;
  g.mesh_grading = 0.1;
  try {
    return read_msh41(generate_tool_mesh(g, default_mesh_cache()));
  } catch (const InputError&) {
    return std::nullopt;  // no gmsh here and no cached mesh (set COSIM_MESH_CACHE)
  }
}

double contact_heat_rate(const Case& c, const coupling::WorkpieceToTool& d,
                         const std::vector<double>& T) {
  double q = 0;
  for (std::size_t s = 0; s < c.interface.segment_count(); ++s) {
    const double ta = T[c.interface.segment_a[s]], tb = T[c.interface.segment_b[s]];
    q += d.weighted_temperature_a[s] + d.weighted_temperature_b[s] + d.friction_heat_a[s] +
         d.friction_heat_b[s] - (d.contact_matrix_aa[s] * ta + d.contact_matrix_ab[s] * tb) -
         (d.contact_matrix_ab[s] * ta + d.contact_matrix_bb[s] * tb);
  }
  return q;
}

double stored_heat(const Case& c, const ThermalMaterial& material, const std::vector<double>& T,
                   double T0) {
  const double capacity = material.density * material.specific_heat;
  double e = 0;
  for (std::size_t t = 0; t < c.mesh.triangle_count(); ++t) {
    const std::uint32_t* v = &c.mesh.triangles[3 * t];
    const double area = triangle_area(c.mesh, v);
    for (int k = 0; k < 3; ++k) e += capacity * area / 3 * (T[v[k]] - T0);
  }
  return e;
}

double max_relative_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double diff = 0, scale = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff = std::max(diff, std::abs(a[i] - b[i]));
    scale = std::max(scale, std::abs(b[i]));
  }
  return diff / scale;
}

}  // namespace cosim::fem::testing
