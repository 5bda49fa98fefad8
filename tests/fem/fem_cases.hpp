// Test helper for the FEM verification cases: a mesh with its groups' roles assembled into what
// ThermalSolver needs, an L2 error by a degree-5 quadrature, and the L2 projection of a function.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "cosim/coupling/interface_data.hpp"
#include "cosim/fem/assembly.hpp"
#include "cosim/fem/mesh.hpp"

namespace cosim::fem::testing {

inline const ThermalMaterial tungsten_carbide{15250.0, 292.0, 88.0};

struct Case {
  TriangleMesh mesh;
  AssembledSystem system;
  ToolInterface interface;
};

// Assembles `mesh` with the named groups Dirichlet at `dirichlet_temperature`, the named
// convection faces, and the contact groups of the interface.
Case make_case(TriangleMesh mesh, const ThermalMaterial& material,
               const std::vector<std::string>& dirichlet, double dirichlet_temperature,
               const std::vector<std::string>& contact,
               const std::vector<std::string>& convection = {}, double coefficient = 0,
               double ambient = 0);

// The solver's forward-Euler stability bound [s] for the case with this interface data.
double explicit_bound(const Case& c, const coupling::WorkpieceToTool& data);

// max_i |a_i - b_i| / max_i |b_i|.
double max_relative_difference(const std::vector<double>& a, const std::vector<double>& b);

// The paper's tool (gamma 0, alpha 11 deg, r 5 um, 1 mm x 1 mm, 3.5 um at the edge to 20.5 um),
// as fem_bench meshes it: 2,716 nodes. Empty when neither gmsh nor a cached mesh is at hand.
std::optional<TriangleMesh> paper_tool_mesh();

// Heat rate into the tool [W/m] through the contact terms of `data` at nodal temperatures T.
double contact_heat_rate(const Case& c, const coupling::WorkpieceToTool& data,
                         const std::vector<double>& T);

// [J/m] int rho cp (T - T0) dA with the lumped quadrature, from the triangle areas.
double stored_heat(const Case& c, const ThermalMaterial& material, const std::vector<double>& T,
                   double T0);

using Field = std::function<double(double x, double y)>;

// ( int (T_h - exact)^2 dA )^(1/2) over the mesh, T_h the P1 interpolant of nodal values.
double l2_error(const TriangleMesh& mesh, const std::vector<double>& nodal, const Field& exact);

// The L2 projection of f onto P1 functions equal to `boundary_value` at the Dirichlet nodes of
// the case (solved with the consistent mass matrix of the free nodes).
std::vector<double> l2_projection(const Case& c, const Field& f, double boundary_value);

}  // namespace cosim::fem::testing
