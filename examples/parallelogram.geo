# A parallelogram ABCD: opposite sides parallel; its diagonals bisect each other.
dimension 2
point A B C D M
parallel A B C D
parallel A D B C
midpoint M A C
prove midpoint M B D
