// The time schemes' and linear solvers' names (scene keys, summaries) and each scheme's theta.
#include "cosim/fem/thermal_solver.hpp"

namespace cosim::fem {

double theta_of(TimeScheme scheme) {
  switch (scheme) {
    case TimeScheme::forward_euler:
      return 0.0;
    case TimeScheme::backward_euler:
      return 1.0;
    case TimeScheme::crank_nicolson:
      return 0.5;
  }
  return 0.0;
}

const char* to_string(TimeScheme scheme) {
  switch (scheme) {
    case TimeScheme::forward_euler:
      return "forward_euler";
    case TimeScheme::backward_euler:
      return "backward_euler";
    case TimeScheme::crank_nicolson:
      return "crank_nicolson";
  }
  return "?";
}

const char* to_string(LinearSolverKind solver) {
  switch (solver) {
    case LinearSolverKind::cg:
      return "cg";
    case LinearSolverKind::direct:
      return "direct";
    case LinearSolverKind::dense:
      return "dense";
  }
  return "?";
}

}  // namespace cosim::fem
