// A block with a cylindrical hole, tetrahedra split into hexes by gmsh's all-hex subdivision.
// gmsh tet_subdivided_hex.geo -3 -format msh41 -bin -o tet_subdivided_hex.msh
SetFactory("OpenCASCADE");
Box(1) = {0, 0, 0, 2, 2, 1};
Cylinder(2) = {0.6, 0.6, 0, 0, 0, 1, 0.25};
BooleanDifference{ Volume{1}; Delete; }{ Volume{2}; Delete; }
Physical Volume("block", 1) = {1};
Mesh.CharacteristicLengthMax = 0.25;
Mesh.SubdivisionAlgorithm = 2;
Mesh.Binary = 1;
