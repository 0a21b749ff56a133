# The paper's Example 5 as stated: ABCD a parallelogram such that AC = BD.  No object can be
# placed last: C, D and the lines through them are placed together as one block.
dimension 2
point A B C D
parallel A B C D
parallel A D B C
equal_distance A C B D
prove perpendicular A B A D
