// Small all-hex mesh: a transfinite quad square extruded in layers, split in two physical volumes, with
// physical bottom and top surfaces.
Point(1) = {0, 0, 0};
Point(2) = {1, 0, 0};
Point(3) = {2, 0, 0};
Point(4) = {2, 1, 0};
Point(5) = {1, 1, 0};
Point(6) = {0, 1, 0};
Line(1) = {1, 2};
Line(2) = {2, 5};
Line(3) = {5, 6};
Line(4) = {6, 1};
Line(5) = {2, 3};
Line(6) = {3, 4};
Line(7) = {4, 5};
Curve Loop(1) = {1, 2, 3, 4};
Plane Surface(1) = {1};
Curve Loop(2) = {5, 6, 7, -2};
Plane Surface(2) = {2};
Transfinite Curve {1, 2, 3, 4, 5, 6, 7} = 4;
Transfinite Surface {1, 2};
Recombine Surface {1, 2};

out1[] = Extrude {0, 0, 0.6} { Surface{1}; Layers{3}; Recombine; };
out2[] = Extrude {0, 0, 0.6} { Surface{2}; Layers{3}; Recombine; };

Physical Volume("left", 1) = {out1[1]};
Physical Volume("right", 2) = {out2[1]};
Physical Surface("bottom", 20) = {1, 2};
Physical Surface("top", 21) = {out1[0], out2[0]};
