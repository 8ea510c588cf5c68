%
(pocket.nc: a rectangular pocket with rounded corners and an inner square with sharp corners,)
(as a CAM tool writes it; mm, absolute; the program's origin is the pocket's lower-left corner:)
(place it with gantry-tau plan --path gcode --file pocket.nc --origin 0.60,2.15,-0.70)
O1000
N10 G21 G17 G90 G94
N20 G54
N30 T1 M6
N40 S12000 M3
N50 G0 X20 Y0 Z10
N60 G1 Z0 F6000
(outer contour, counter-clockwise, 20 mm corner radius)
N70 G1 X280 Y0 F24000
N80 G3 X300 Y20 I0 J20
N90 G1 X300 Y180
N100 G3 X280 Y200 I-20 J0
N110 G1 X20 Y200
N120 G3 X0 Y180 I0 J-20
N130 G1 X0 Y20
N140 G3 X20 Y0 I20 J0
(inner square, sharp corners: blended within the tolerance)
N150 G1 X80 Y50 F18000
N160 G1 X220 Y50
N170 G1 X220 Y150
N180 G1 X80 Y150
N190 G1 X80 Y50
(a semicircle through the middle, by R)
N200 G2 X220 Y50 R70
N210 G0 Z10
N220 M5
N230 M30
%
