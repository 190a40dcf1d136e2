# NOMINAL mount of drone 0 of data/robots/ls2n-fpr.yaml (the simulator's: the camera 5 cm
# ahead of and 5 cm above the body centre, looking at the marker at the nominal configuration).
# Not a calibration: run fpr-calibrate handeye on your robot and point your drone file at its result.
# p in metres, q = [qw, qx, qy, qz]; X_BC: camera C in the body B, X_PM: marker M in the platform P.
X_BC: {p: [0.05, 0, 0.05], q: [0.6534240644879586, -0.2702535697230215, 0.2702535697230216, -0.6534240644879586]}
X_PM: {p: [0, 0, -0.01], q: [0, 1, 0, 0]}
