# Pappus: A, B, C on a line, A1, B1, C1 on another; the cross joins meet on a line.
dimension 2
point A B C A1 B1 C1 X Y Z
collinear A B C
collinear A1 B1 C1
collinear A B1 X
collinear A1 B X
collinear A C1 Y
collinear A1 C Y
collinear B C1 Z
collinear B1 C Z
prove collinear X Y Z
