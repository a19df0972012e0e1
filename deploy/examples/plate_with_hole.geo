// A 4 x 2 plate with a hole, two material blocks (left/right), all quads.
// Regenerate: gmsh plate_with_hole.geo -2 -format msh41 -o plate_with_hole.msh
SetFactory("OpenCASCADE");
Rectangle(1) = {0, 0, 0, 2, 2};
Rectangle(2) = {2, 0, 0, 2, 2};
Disk(3) = {2, 1, 0, 0.5};
BooleanDifference{ Surface{1, 2}; Delete; }{ Surface{3}; Delete; }
Coherence;
Physical Surface("left", 1) = {1};
Physical Surface("right", 2) = {2};
Physical Curve("boundary", 10) = Boundary{ Surface{1, 2}; };
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.SubdivisionAlgorithm = 1;
Mesh.CharacteristicLengthMax = 0.1;
Mesh.Binary = 1;
