# A rhombus in space: a parallelogram with perpendicular diagonals has equal sides.
dimension 3
point A B C D
parallel A B C D
parallel A D B C
perpendicular A C B D
prove equal_distance A B B C
