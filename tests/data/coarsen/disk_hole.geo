// A disk of radius 2 with a small hole, all quads: an unstructured mesh with no structured patch.
// gmsh disk_hole.geo -2 -format msh41 -o disk_hole.msh
SetFactory("OpenCASCADE");
Disk(1) = {0, 0, 0, 2};
Disk(2) = {1.3, 0.9, 0, 0.2};
BooleanDifference{ Surface{1}; Delete; }{ Surface{2}; Delete; }
Physical Surface(1) = {1};
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.SubdivisionAlgorithm = 1;
Mesh.CharacteristicLengthMax = 0.12;
Mesh.Binary = 1;
