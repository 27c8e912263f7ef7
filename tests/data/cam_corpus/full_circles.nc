; FULL CIRCLES BY CENTRE OFFSETS ONLY, LINUXCNC-STYLE WITH P TURNS
; endpoint omitted = same as start point -> full 360 deg circle
; tool 4 = 3 mm flat end mill, circular grooves 0.8 deep
G21 G17 G90 G94 G40 G49 G80
G54
T4 M6
G43 H4
S9000 M3
M8
G0 Z15
; circle 1 - centre X-30 Y0, R10, clockwise
G0 X-20 Y0
G0 Z2
G1 Z-0.8 F150
G2 I-10 J0 F600
G0 Z2
; circle 2 - centre X0 Y0, R15, counter-clockwise
G0 X15 Y0
G1 Z-0.8 F150
G3 I-15 J0 F600
G0 Z2
; circle 3 - centre X0 Y25, R8, start at top
G0 X0 Y33
G1 Z-0.8 F150
G2 I0 J-8 F600
G0 Z2
; circle 4 - centre X30 Y0, R8, two full turns with P2 as a spring pass
G0 X38 Y0
G1 Z-0.8 F150
G2 X38 Y0 I-8 J0 P2 F500
G0 Z15
M9
M5
G0 X0 Y-30
M2
