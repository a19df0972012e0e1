// An L-shaped bracket extruded into hexes, two blocks (foot and upright).
// Regenerate: gmsh bracket.geo -3 -format msh41 -o bracket.msh
lc = 0.25;
Point(1) = {0, 0, 0, lc}; Point(2) = {3, 0, 0, lc}; Point(3) = {3, 1, 0, lc};
Point(4) = {1, 1, 0, lc}; Point(5) = {1, 3, 0, lc}; Point(6) = {0, 3, 0, lc};
Point(7) = {0, 1, 0, lc};
Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 7}; Line(5) = {7, 1};
Line(6) = {4, 5}; Line(7) = {5, 6}; Line(8) = {6, 7};
Curve Loop(1) = {1, 2, 3, 4, 5}; Plane Surface(1) = {1};
Curve Loop(2) = {-4, 6, 7, 8}; Plane Surface(2) = {2};
Recombine Surface{1, 2};
ext[] = Extrude {0, 0, 1} { Surface{1, 2}; Layers{4}; Recombine; };
Physical Volume("foot", 1) = {1};
Physical Volume("upright", 2) = {2};
Physical Surface("base", 20) = {1, 2};
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.Binary = 1;
