// A 4 x 2 plate with a hole at (1, 1), all quads, two blocks (x < 2 and x > 2), for coarsening tests.
// gmsh plate_hole.geo -2 -format msh41 -bin -o plate_hole.msh
SetFactory("OpenCASCADE");
Rectangle(1) = {0, 0, 0, 2, 2};
Rectangle(2) = {2, 0, 0, 2, 2};
Disk(3) = {1, 1, 0, 0.3};
BooleanDifference{ Surface{1}; Delete; }{ Surface{3}; Delete; }
Coherence;
Physical Surface("left", 1) = {1};
Physical Surface("right", 2) = {2};
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.SubdivisionAlgorithm = 1;
Mesh.CharacteristicLengthMax = 0.1;
Mesh.Binary = 1;
