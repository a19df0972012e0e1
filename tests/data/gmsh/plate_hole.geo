// Quad plate with a hole: two physical surfaces (left with the hole, right plain) and physical boundary
// curves. All quads: Frontal-Delaunay for quads (6), recombined, then subdivided.
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.SubdivisionAlgorithm = 1;
Mesh.MeshSizeFactor = 1;
lc = 0.6;

Point(1) = {0, 0, 0, lc};
Point(2) = {2, 0, 0, lc};
Point(3) = {4, 0, 0, lc};
Point(4) = {4, 2, 0, lc};
Point(5) = {2, 2, 0, lc};
Point(6) = {0, 2, 0, lc};
Point(7) = {1, 1, 0, lc};  // hole centre
Point(8) = {1.5, 1, 0, lc};
Point(9) = {1, 1.5, 0, lc};
Point(10) = {0.5, 1, 0, lc};
Point(11) = {1, 0.5, 0, lc};

Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 5};
Line(5) = {5, 6};
Line(6) = {6, 1};
Line(7) = {2, 5};
Circle(8) = {8, 7, 9};
Circle(9) = {9, 7, 10};
Circle(10) = {10, 7, 11};
Circle(11) = {11, 7, 8};

Curve Loop(1) = {1, 7, 5, 6};
Curve Loop(2) = {8, 9, 10, 11};
Plane Surface(1) = {1, 2};
Curve Loop(3) = {2, 3, 4, -7};
Plane Surface(2) = {3};

Physical Surface("left", 1) = {1};
Physical Surface("right", 2) = {2};
Physical Curve("outer", 10) = {1, 2, 3, 4, 5, 6};
Physical Curve("hole", 11) = {8, 9, 10, 11};
