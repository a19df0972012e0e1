// A 4 x 2 plate with a hole at (1, 1), recombined quads extruded into 8 hex layers, two blocks.
// gmsh plate_hole_hex.geo -3 -format msh41 -bin -o plate_hole_hex.msh
SetFactory("OpenCASCADE");
Rectangle(1) = {0, 0, 0, 2, 2};
Rectangle(2) = {2, 0, 0, 2, 2};
Disk(3) = {1, 1, 0, 0.3};
BooleanDifference{ Surface{1}; Delete; }{ Surface{3}; Delete; }
Coherence;
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.CharacteristicLengthMax = 0.07;
Recombine Surface{1, 2};
// One Extrude for both surfaces, so the blocks share the interface faces.
Extrude {0, 0, 0.4} { Surface{1, 2}; Layers{8}; Recombine; }
Physical Volume("left", 1) = {1};
Physical Volume("right", 2) = {2};
Mesh.Binary = 1;
