# The rectangle (Bondyfalat-Mourrain-Papadopoulo, Example 5): a parallelogram with equal
# diagonals has a right angle.  The parallelogram is given by its diagonals bisecting each
# other at O, the equal diagonals by |OA| = |OB| -- a form that has a constructive order.
dimension 2
point A C O B D
midpoint O A C
midpoint O B D
equal_distance O A O B
prove perpendicular A B A D
prove parallel A B C D
prove equal_distance A C B D
