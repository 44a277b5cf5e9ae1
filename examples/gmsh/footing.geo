// Strip footing on a two-layer soil (half model, symmetry plane x = 0), plane strain.
// A stiff crust (0.8 <= y <= 1) over soil (0 <= y <= 0.8); the footing pressure acts on the
// top from x = 0 to x = 0.25. Generate the mesh the scene uses with
//   gmsh -2 -order 2 -format msh41 footing.geo -o footing.msh
// (order 2: 6-node triangles; `-order 3` for 10-node triangles, drop `-order 2` for 3-node ones).
h = 0.2;     // element size (m)
B = 0.25;    // half width of the footing (m)

Point(1) = {0, 0, 0, h};
Point(2) = {2, 0, 0, h};
Point(3) = {2, 0.8, 0, h};
Point(4) = {0, 0.8, 0, h};
Point(5) = {2, 1, 0, h};
Point(6) = {B, 1, 0, h / 2};
Point(7) = {0, 1, 0, h / 2};

Line(1) = {1, 2};   // bottom
Line(2) = {2, 3};   // right, soil
Line(3) = {3, 4};   // layer interface
Line(4) = {4, 1};   // symmetry, soil
Line(5) = {3, 5};   // right, crust
Line(6) = {5, 6};   // free surface
Line(7) = {6, 7};   // under the footing
Line(8) = {7, 4};   // symmetry, crust

Curve Loop(1) = {1, 2, 3, 4};
Plane Surface(1) = {1};
Curve Loop(2) = {-3, 5, 6, 7, 8};
Plane Surface(2) = {2};

Physical Surface("soil", 1) = {1};
Physical Surface("crust", 2) = {2};
Physical Curve("bottom", 11) = {1};
Physical Curve("right", 12) = {2, 5};
Physical Curve("symmetry", 13) = {4, 8};
Physical Curve("surface", 14) = {6};
Physical Curve("footing", 15) = {7};
Physical Point("corner", 21) = {7};
