// An L-shaped bracket (3 x 3 with a 2 x 2 notch) with a bolt hole, recombined quads extruded into 8 hex
// layers, one block.  gmsh l_bracket_hex.geo -3 -format msh41 -bin -o l_bracket_hex.msh
SetFactory("OpenCASCADE");
Rectangle(1) = {0, 0, 0, 3, 1.2};
Rectangle(2) = {0, 0, 0, 1.2, 3};
BooleanUnion{ Surface{1}; Delete; }{ Surface{2}; Delete; }
Disk(10) = {0.6, 2.4, 0, 0.25};
BooleanDifference{ Surface{1}; Delete; }{ Surface{10}; Delete; }
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.CharacteristicLengthMax = 0.07;
Recombine Surface{1};
a[] = Extrude {0, 0, 0.4} { Surface{1}; Layers{8}; Recombine; };
Physical Volume("bracket", 1) = {a[1]};
Mesh.Binary = 1;
