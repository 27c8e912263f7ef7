; HELICAL THREAD MILL, LINUXCNC/RS274NGC STYLE WITH P TURNS
; hole 1: M20x1.5 internal thread at X0 Y0, climb from the bottom, G3 upward = right-hand thread
; hole 2: helical bore 18 dia at X-35 Y0, 3 turns at 1.0 pitch down to Z-3
; tool 9 = 12 mm single-form thread mill, used for both holes, G54 origin at top of stock
G21 G17 G90 G94 G40 G49 G80
G54
T9 M6
G43 H9
S5000 M3
M8
G0 Z15
; --- hole 1: thread mill, path radius = 20 minus 12, halved = 4 ---
G0 X0 Y0
G0 Z2
G1 Z-8 F400
G3 X4 Y0 I2 J0 F150 ; 180 deg arc lead-in from hole centre, tangent at X4 Y0
G3 X4 Y0 Z-2 I-4 J0 P4 F200 ; 4 turns x 1.5 pitch = 6 mm rise
G3 X0 Y0 I-2 J0 ; 180 deg arc lead-out back to hole centre
G0 Z15
; --- hole 2: helical interpolation down, then clean-up circle ---
G0 X-32 Y0
G0 Z2
G1 Z0 F300
G2 X-32 Y0 Z-3 I-3 J0 P3 F400
G2 X-32 Y0 I-3 J0
G1 X-35 Y0
G0 Z15
M9
M5
G0 X0 Y30
M2
