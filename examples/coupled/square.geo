# A square by its properties: a parallelogram with equal and perpendicular diagonals.
dimension 2
point A B C D
parallel A B C D
parallel A D B C
equal_distance A C B D
perpendicular A C B D
prove perpendicular A B A D
prove equal_distance A B B C
