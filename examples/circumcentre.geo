# The circumcentre as the meet of two perpendicular bisectors: it is equidistant from B and C.
dimension 2
point A B C M N O
midpoint M A B
midpoint N A C
perpendicular O M A B
perpendicular O N A C
prove equal_distance O B O C
prove equal_distance O A O B
