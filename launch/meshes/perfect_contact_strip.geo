// The FEM body of the perfect-contact test: a long WC strip, W x Ly, its contact face y = 0
// towards the SPH strip, structured, graded towards the contact face (3 um there, ~9 um far).
// launch/cosim meshes it into perfect_contact_strip.msh when that is missing or older.
W = 30e-6;
Ly = 0.3e-3;
Point(1) = {0, 0, 0};
Point(2) = {W, 0, 0};
Point(3) = {W, Ly, 0};
Point(4) = {0, Ly, 0};
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 1};
Curve Loop(1) = {1, 2, 3, 4};
Plane Surface(1) = {1};
Transfinite Curve {1, 3} = 11;
Transfinite Curve {2} = 51 Using Progression 1.045;
Transfinite Curve {4} = 51 Using Progression 1 / 1.045;
Transfinite Surface {1};
Physical Curve("contact") = {1};
Physical Curve("sides") = {2, 4};
Physical Curve("far") = {3};
Physical Surface("tool") = {1};
