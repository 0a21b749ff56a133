# An isosceles trapezoid by equal diagonals, stated through its axis: AB parallel to CD, the
# midpoints M of AB and N of CD on a line perpendicular to both, and AC = BD.
dimension 2
point A B C D M N
parallel A B C D
midpoint M A B
midpoint N C D
perpendicular M N A B
equal_distance A C B D
prove equal_distance A D B C
