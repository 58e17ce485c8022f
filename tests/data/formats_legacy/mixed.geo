// Small mixed mesh: lower half hexahedra, upper half tetrahedra with pyramids on the shared face.
lc = 0.5;
Point(1) = {0,0,0,lc}; Point(2) = {1,0,0,lc}; Point(3) = {1,1,0,lc}; Point(4) = {0,1,0,lc};
Line(1) = {1,2}; Line(2) = {2,3}; Line(3) = {3,4}; Line(4) = {4,1};
Curve Loop(1) = {1,2,3,4}; Plane Surface(1) = {1};
Transfinite Curve{1,2,3,4} = 3; Transfinite Surface{1}; Recombine Surface{1};
low[] = Extrude {0,0,0.5} { Surface{1}; Layers{2}; Recombine; };
up[] = Extrude {0,0,0.5} { Surface{low[0]}; };
Physical Volume("hex") = {low[1]};
Physical Volume("tetpyr") = {up[1]};
