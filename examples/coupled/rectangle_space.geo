# Example 5 in space: a parallelogram ABCD with equal diagonals is a rectangle.
dimension 3
point A B C D
parallel A B C D
parallel A D B C
equal_distance A C B D
prove perpendicular A B A D
