# Desargues: triangles ABC and A1B1C1 in perspective from O are in perspective from a line.
dimension 2
point O A B C A1 B1 C1 P Q R
collinear O A A1
collinear O B B1
collinear O C C1
collinear A B P
collinear A1 B1 P
collinear A C Q
collinear A1 C1 Q
collinear B C R
collinear B1 C1 R
prove collinear P Q R
