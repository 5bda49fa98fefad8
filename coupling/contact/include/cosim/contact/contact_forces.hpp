// The contact forces summed over the particles, per unit depth, and the specific cutting and
// passive forces they make on the tool.
#pragma once

namespace cosim::contact {

// Sums over the particles [N/m]: the forces the tool puts on the workpiece.
struct ContactForces {
  double normal_x = 0, normal_y = 0;
  double friction_x = 0, friction_y = 0;
};

// The specific cutting and passive forces [N/m] the workpiece puts on the tool: Fc against the
// cutting direction e_c (the resistance to the cut), Fp along e_c turned +90 degrees (for a cut
// along +x over a workpiece below the tool, the push that lifts the tool).
struct CuttingForces {
  double cutting = 0;
  double passive = 0;
};
CuttingForces cutting_forces(const ContactForces& forces, const double cutting_direction[2]);

}  // namespace cosim::contact
