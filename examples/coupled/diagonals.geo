# A quadrilateral whose diagonals bisect each other and have equal lengths is a rectangle:
# B and D are placed together (each is the other's reflection in M, at the distance of AC).
dimension 2
point A B C D M
midpoint M A C
midpoint M B D
equal_distance A C B D
prove perpendicular A B A D
prove concyclic A B C D
