# The circle through three points; its centre is equidistant from them.
dimension 2
point A B C O D
circle c
on A c
on B c
on C c
center O c
on D c
prove equal_distance O A O B
prove equal_distance O D O C
prove concyclic A B C D
