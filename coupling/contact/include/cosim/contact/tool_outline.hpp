// A cutting tool's boundary outline (rake face, rounded cutting edge, clearance face, tool body)
// as an InterfaceDefinition: for tests, benchmarks and mock partners that need a real tool shape.
#pragma once

#include "cosim/coupling/interface_data.hpp"

namespace cosim::contact {

// Tool frame: the sharp tip (where rake and clearance faces would meet without the rounding)
// at the origin; the rake face rises from it, leaning back by the rake angle; the clearance
// face runs back (towards -x) rising by the clearance angle; the tool cuts towards +x.
struct ToolOutlineSpec {
  double rake_angle = 0.0;           // gamma [rad]
  double clearance_angle = 0.19199;  // alpha [rad] (11 degrees)
  double edge_radius = 5e-6;         // r [m]; 0: a sharp edge
  double rake_length = 100e-6;       // [m] from the tip to the top of the rake face
  double clearance_length = 60e-6;   // [m] from the tip to where the clearance face meets the body
  double body_length = 100e-6;       // [m] of the body's horizontal underside behind the clearance
                                     //   face (a reflex corner where they meet); 0: the
                                     //   clearance face ends at the back face (a convex corner)
  double segment_length = 5e-6;      // [m] target length on the straight faces
  int edge_segments = 12;            // segments on the rounded edge
};

// Nodes counter-clockwise starting at the rounded edge; rake, edge and clearance segments may
// contact, the body's may not. Throws cosim::InputError for an impossible shape.
coupling::InterfaceDefinition make_tool_outline(const ToolOutlineSpec& spec);

}  // namespace cosim::contact
