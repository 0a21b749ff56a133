# A kite by its diagonals: AC is perpendicular to BD and goes through the midpoint M of BD;
# M and D are placed together (each needs the other).
dimension 2
point A B C D M
midpoint M B D
collinear A M C
perpendicular A C B D
prove equal_distance A B A D
prove equal_distance C B C D
