# Simson line: the feet of the perpendiculars from a point of the circumcircle onto the
# sides of the triangle are collinear.
dimension 2
point A B C P D E F
circle c
on A c
on B c
on C c
on P c
collinear B C D
perpendicular P D B C
collinear A C E
perpendicular P E A C
collinear A B F
perpendicular P F A B
prove collinear D E F
