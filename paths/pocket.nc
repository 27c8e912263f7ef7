(TriMule pocket: 60 x 40 mm, R5 corners, 4 mm deep in two levels of 2 mm)
(Tool: a 6 mm end mill. The program gives the tool tip, the centre of the end face, so every)
(coordinate below is the tool centre, 3 mm inside the wall. Work frame G54: the origin at the)
(pocket centre on the top face, Z up out of the part. Units: mm and mm/min.)
(The loops run counter-clockwise with G3 corners: climb milling, the spindle turning clockwise.)
(Within a loop every join is tangent. The corners, where the planner stops exactly: the)
(plunges and the ends of the helices, the step-overs, the lead-ins and the retracts.)
N10 G21 G90 G17 G94 G54 (mm, absolute, XY plane, feed per minute, work offset 1)
N20 G0 X0 Y0 Z5 (initial positioning over the pocket centre, 5 mm above the top face)
N30 M3 S6000 (spindle on, clockwise, 6000 rev/min)
(=== level 1: floor at Z-2 ===)
N40 G0 Z2 (rapid down to 2 mm above the top face)
N50 G1 Z0.5 F300 (plunge at 300 mm/min to the start of the helix, 0.5 mm above the material)
(helical entry: two full turns of radius 3 mm about X-3 Y0, 1.25 mm down per turn, at 600 mm/min)
N60 G2 X0 Y0 I-3 J0 Z-0.75 F600
N70 G2 X0 Y0 I-3 J0 Z-2
(out along the helix's last tangent, -Y, to the first loop, at the wall feed of 1200 mm/min)
N80 G1 X0 Y-5 F1200
(loop 1 of 4: a 30 x 10 mm rounded rectangle, corner radius 2 mm, counter-clockwise from X0 Y-5)
N90 G1 X13 Y-5
N100 G3 X15 Y-3 I0 J2
N110 G1 X15 Y3
N120 G3 X13 Y5 I-2 J0
N130 G1 X-13 Y5
N140 G3 X-15 Y3 I0 J-2
N150 G1 X-15 Y-3
N160 G3 X-13 Y-5 I2 J0
N170 G1 X0 Y-5
N180 G1 X0 Y-8 (step over 3 mm to the next loop: a corner, exact stop)
(loop 2 of 4: a 36 x 16 mm rounded rectangle, corner radius 2 mm, counter-clockwise from X0 Y-8)
N190 G1 X16 Y-8
N200 G3 X18 Y-6 I0 J2
N210 G1 X18 Y6
N220 G3 X16 Y8 I-2 J0
N230 G1 X-16 Y8
N240 G3 X-18 Y6 I0 J-2
N250 G1 X-18 Y-6
N260 G3 X-16 Y-8 I2 J0
N270 G1 X0 Y-8
N280 G1 X0 Y-11 (step over 3 mm to the next loop: a corner, exact stop)
(loop 3 of 4: a 42 x 22 mm rounded rectangle, corner radius 2 mm, counter-clockwise from X0 Y-11)
N290 G1 X19 Y-11
N300 G3 X21 Y-9 I0 J2
N310 G1 X21 Y9
N320 G3 X19 Y11 I-2 J0
N330 G1 X-19 Y11
N340 G3 X-21 Y9 I0 J-2
N350 G1 X-21 Y-9
N360 G3 X-19 Y-11 I2 J0
N370 G1 X0 Y-11
N380 G1 X0 Y-14 (step over 3 mm to the next loop: a corner, exact stop)
(loop 4 of 4: a 48 x 28 mm rounded rectangle, corner radius 2 mm, counter-clockwise from X0 Y-14)
N390 G1 X22 Y-14
N400 G3 X24 Y-12 I0 J2
N410 G1 X24 Y12
N420 G3 X22 Y14 I-2 J0
N430 G1 X-22 Y14
N440 G3 X-24 Y12 I0 J-2
N450 G1 X-24 Y-12
N460 G3 X-22 Y-14 I2 J0
N470 G1 X0 Y-14
(finishing pass on the wall: the tool centre 3 mm inside the 60 x 40 mm R5 wall)
N480 G1 X-3 Y-14 (to the start of the lead-in arc)
N490 G3 X0 Y-17 I3 J0 (lead-in: a quarter circle of radius 3 mm, tangent to the wall at X0 Y-17)
N500 G1 X25 Y-17
N510 G3 X27 Y-15 I0 J2
N520 G1 X27 Y15
N530 G3 X25 Y17 I-2 J0
N540 G1 X-25 Y17
N550 G3 X-27 Y15 I0 J-2
N560 G1 X-27 Y-15
N570 G3 X-25 Y-17 I2 J0
N580 G1 X0 Y-17
N590 G3 X3 Y-14 I0 J3 (lead-out: a quarter circle tangent to the wall, away from it)
N600 G0 Z5 (retract to the clearance height)
(=== level 2: floor at Z-4 ===)
N610 G0 X0 Y0 (rapid back over the pocket centre at the clearance height)
N620 G0 Z2 (rapid down to 2 mm above the top face)
N630 G1 Z-1.5 F300 (plunge at 300 mm/min to the start of the helix, 0.5 mm above the material)
(helical entry: two full turns of radius 3 mm about X-3 Y0, 1.25 mm down per turn, at 600 mm/min)
N640 G2 X0 Y0 I-3 J0 Z-2.75 F600
N650 G2 X0 Y0 I-3 J0 Z-4
(out along the helix's last tangent, -Y, to the first loop, at the wall feed of 1200 mm/min)
N660 G1 X0 Y-5 F1200
(loop 1 of 4: a 30 x 10 mm rounded rectangle, corner radius 2 mm, counter-clockwise from X0 Y-5)
N670 G1 X13 Y-5
N680 G3 X15 Y-3 I0 J2
N690 G1 X15 Y3
N700 G3 X13 Y5 I-2 J0
N710 G1 X-13 Y5
N720 G3 X-15 Y3 I0 J-2
N730 G1 X-15 Y-3
N740 G3 X-13 Y-5 I2 J0
N750 G1 X0 Y-5
N760 G1 X0 Y-8 (step over 3 mm to the next loop: a corner, exact stop)
(loop 2 of 4: a 36 x 16 mm rounded rectangle, corner radius 2 mm, counter-clockwise from X0 Y-8)
N770 G1 X16 Y-8
N780 G3 X18 Y-6 I0 J2
N790 G1 X18 Y6
N800 G3 X16 Y8 I-2 J0
N810 G1 X-16 Y8
N820 G3 X-18 Y6 I0 J-2
N830 G1 X-18 Y-6
N840 G3 X-16 Y-8 I2 J0
N850 G1 X0 Y-8
N860 G1 X0 Y-11 (step over 3 mm to the next loop: a corner, exact stop)
(loop 3 of 4: a 42 x 22 mm rounded rectangle, corner radius 2 mm, counter-clockwise from X0 Y-11)
N870 G1 X19 Y-11
N880 G3 X21 Y-9 I0 J2
N890 G1 X21 Y9
N900 G3 X19 Y11 I-2 J0
N910 G1 X-19 Y11
N920 G3 X-21 Y9 I0 J-2
N930 G1 X-21 Y-9
N940 G3 X-19 Y-11 I2 J0
N950 G1 X0 Y-11
N960 G1 X0 Y-14 (step over 3 mm to the next loop: a corner, exact stop)
(loop 4 of 4: a 48 x 28 mm rounded rectangle, corner radius 2 mm, counter-clockwise from X0 Y-14)
N970 G1 X22 Y-14
N980 G3 X24 Y-12 I0 J2
N990 G1 X24 Y12
N1000 G3 X22 Y14 I-2 J0
N1010 G1 X-22 Y14
N1020 G3 X-24 Y12 I0 J-2
N1030 G1 X-24 Y-12
N1040 G3 X-22 Y-14 I2 J0
N1050 G1 X0 Y-14
(finishing pass on the wall: the tool centre 3 mm inside the 60 x 40 mm R5 wall)
N1060 G1 X-3 Y-14 (to the start of the lead-in arc)
N1070 G3 X0 Y-17 I3 J0 (lead-in: a quarter circle of radius 3 mm, tangent to the wall at X0 Y-17)
N1080 G1 X25 Y-17
N1090 G3 X27 Y-15 I0 J2
N1100 G1 X27 Y15
N1110 G3 X25 Y17 I-2 J0
N1120 G1 X-25 Y17
N1130 G3 X-27 Y15 I0 J-2
N1140 G1 X-27 Y-15
N1150 G3 X-25 Y-17 I2 J0
N1160 G1 X0 Y-17
N1170 G3 X3 Y-14 I0 J3 (lead-out: a quarter circle tangent to the wall, away from it)
N1180 G0 Z5 (retract to the clearance height)
(=== end ===)
N1190 M5 (spindle off)
N1200 M30 (program end)
