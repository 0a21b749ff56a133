# A rhombus by its diagonals: a parallelogram whose diagonals are perpendicular has equal
# sides.
dimension 2
point A B C D
parallel A B C D
parallel A D B C
perpendicular A C B D
prove equal_distance A B B C
prove equal_distance A B A D
