# A square in space by its properties: a parallelogram with equal, perpendicular diagonals.
dimension 3
point A B C D
parallel A B C D
parallel A D B C
equal_distance A C B D
perpendicular A C B D
prove perpendicular A B A D
prove equal_distance A B B C
