// An L-shaped bracket (3 x 3 with a 2 x 2 notch) with a bolt hole, all quads, one block.
// gmsh l_bracket.geo -2 -format msh41 -bin -o l_bracket.msh
SetFactory("OpenCASCADE");
Rectangle(1) = {0, 0, 0, 3, 1.2};
Rectangle(2) = {0, 0, 0, 1.2, 3};
BooleanUnion{ Surface{1}; Delete; }{ Surface{2}; Delete; }
Disk(10) = {0.6, 2.4, 0, 0.25};
BooleanDifference{ Surface{1}; Delete; }{ Surface{10}; Delete; }
Physical Surface("bracket", 1) = {1};
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.SubdivisionAlgorithm = 1;
Mesh.CharacteristicLengthMax = 0.1;
Mesh.Binary = 1;
