# Euler line: centroid G, circumcentre O and orthocentre H are collinear.
dimension 2
point A B C A1 B1 G O H
midpoint A1 B C
midpoint B1 A C
collinear A A1 G
collinear B B1 G
equal_distance O A O B
equal_distance O A O C
perpendicular A H B C
perpendicular B H A C
prove collinear G O H
prove equal_distance O B O C
