# The altitudes of a triangle are concurrent.
dimension 2
point A B C H
perpendicular A H B C
perpendicular B H A C
prove perpendicular C H A B
