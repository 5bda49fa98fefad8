// The FEM square patch of the two-body test (PHYSICS.md section 7, A2), graded towards the contact
// face: L x L, 40 squares along the face (7.5 um: three particle spacings each, as the paper's
// test asks), normal to it 64 elements over [0, L/2] growing by 1.02 from 1.18 um at the face to
// 4.09 um at the centre, then 25 of 6 um; two triangles per quad. Groups contact (y = 0, towards
// the SPH patch), sides, top. Why these sizes: docs/validation.md (the early front's P1 error).
// launch/cosim meshes it into two_body_graded.msh when that is missing (gmsh -2 -format msh41).
L = 0.3e-3;
along = 40;          // elements along the contact face
near = 64;           // elements normal to the face in [0, L/2], geometric
growth = 1.02;       // size ratio of neighbouring elements there, from the face
far = 25;            // elements in [L/2, L], uniform
Point(1) = {0, 0, 0};
Point(2) = {L, 0, 0};
Point(3) = {L, L / 2, 0};
Point(4) = {0, L / 2, 0};
Point(5) = {L, L, 0};
Point(6) = {0, L, 0};
Line(1) = {1, 2};  // contact face
Line(2) = {2, 3};  // right side, upwards
Line(3) = {4, 3};  // the centre line, left to right
Line(4) = {1, 4};  // left side, upwards
Line(5) = {3, 5};
Line(6) = {6, 5};  // top, left to right
Line(7) = {4, 6};
Curve Loop(1) = {1, 2, -3, -4};
Plane Surface(1) = {1};
Curve Loop(2) = {3, 5, -6, -7};
Plane Surface(2) = {2};
Transfinite Curve {1, 3, 6} = along + 1;
Transfinite Curve {2, 4} = near + 1 Using Progression growth;
Transfinite Curve {5, 7} = far + 1;
Transfinite Surface {1};
Transfinite Surface {2};
Physical Curve("contact") = {1};
Physical Curve("sides") = {2, 4, 5, 7};
Physical Curve("top") = {6};
Physical Surface("tool") = {1, 2};
