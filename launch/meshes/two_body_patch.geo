// The FEM square patch of the two-body test (PHYSICS.md section 7, A2): L x L, structured
// n x n (two triangles per square), groups contact (y = 0, towards the SPH patch), sides, top.
// launch/cosim meshes it into two_body_patch.msh when that is missing (gmsh -2 -format msh41).
L = 0.3e-3;
n = 40;
Point(1) = {0, 0, 0};
Point(2) = {L, 0, 0};
Point(3) = {L, L, 0};
Point(4) = {0, L, 0};
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 1};
Curve Loop(1) = {1, 2, 3, 4};
Plane Surface(1) = {1};
Transfinite Curve {1, 2, 3, 4} = n + 1;
Transfinite Surface {1};
Physical Curve("contact") = {1};
Physical Curve("sides") = {2, 4};
Physical Curve("top") = {3};
Physical Surface("tool") = {1};
