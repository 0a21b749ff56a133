# A circle through A and B centred at the midpoint M of AB: "B on c" is redundant.
dimension 2
point A B M P
circle c
midpoint M A B
center M c
on A c
on B c
on P c
prove perpendicular P A P B    # Thales
