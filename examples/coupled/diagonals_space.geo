# In space too: diagonals that bisect each other with equal lengths make a rectangle.
dimension 3
point A B C D M
midpoint M A C
midpoint M B D
equal_distance A C B D
prove perpendicular A B A D
prove coplanar A B C D
