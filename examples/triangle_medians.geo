# The median configuration (Bondyfalat-Mourrain-Papadopoulo, Example 4):
# A1, B1, C1 are the midpoints of BC, AC, AB.
dimension 2
point A B C A1 B1 C1
midpoint A1 B C
midpoint B1 A C
midpoint C1 A B
prove concurrent A A1 B B1 C C1     # the medians meet (at the centroid)
prove parallel B1 C1 B C            # the midline is parallel to the base
prove bracket |A C A1| |B B1 C1| - |A A1 C1| |B C B1|
