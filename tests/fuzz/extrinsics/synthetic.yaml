# X_BC: camera C in the quadrotor body B; X_PM: marker M in the platform P (eq. 14).
# p in metres, q = [qw, qx, qy, qz].
X_BC: {p: [0, 0, 0.05], q: [0.7071067811865476, 0, 0, -0.7071067811865475]}
X_PM: {p: [0, 0, -0.02], q: [6.123233995736766e-17, 1, 0, 0]}
