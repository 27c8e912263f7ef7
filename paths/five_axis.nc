(TriMule five-axis contour: a circle of radius 30 mm at Z0 with the tool leaning radially)
(The program gives the tool tip, and A and C turn a virtual AC head in the work frame: the)
(tool axis is Rz[C] Rx[A] times -Z, so C = phi - 90 deg leans the tool away from the circle's)
(centre at the polar angle phi. The tip follows each block exactly while A and C turn, RTCP,)
(both linear along the block. Work frame G54: origin at the circle's centre, Z up.)
(Units: mm, deg and mm/min.)
N10 G21 G90 G17 G94 G54 (mm, absolute, XY plane, feed per minute, work offset 1)
N20 G0 X30 Y-10 Z5 A0 C-90 (initial positioning: 10 mm before the circle, tool upright)
N30 M3 S8000 (spindle on, clockwise, 8000 rev/min)
N40 G0 Z1 (rapid down to 1 mm above the surface)
N50 G1 Z0 F300 (feed down to the surface at 300 mm/min)
(lead-in along +Y, tangent to the circle at X30 Y0: A ramps 0 to 15 deg over 10 mm of tip travel)
N60 G1 X30 Y0 A15 F1200
(four counter-clockwise quarter circles about the origin at 1200 mm/min. C = phi - 90 deg)
(turns from -90 to 270 deg with the tip; A goes 15, 12.5, 10, 12.5, 15 deg, so both sweep)
N70 G3 X0 Y30 I-30 J0 A12.5 C0
N80 G3 X-30 Y0 I0 J-30 A10 C90
N90 G3 X0 Y-30 I30 J0 A12.5 C180
N100 G3 X30 Y0 I0 J30 A15 C270
(lead-out along +Y, tangent to the circle: A back to 0 over 10 mm, C stays at 270 deg)
N110 G1 X30 Y10 A0
N120 G0 Z5 (retract to 5 mm above the surface)
N130 M5 (spindle off)
N140 M30 (program end)
