# A four-legged variant of the LS2N robot (an example, not a built robot): the
# same legs and quadrotors on a square pattern, to exercise n > 3 (the FKM of
# eq. 6 is then a least-squares pseudo-inverse). Format: docs/robot-file.md.
format: fpr-robot/1
name: square-4leg

platform:
  mass: 0.35
  inertia: [1.2e-3, 1.2e-3, 2.2e-3]

# axis_P omitted: it defaults to z_P x r_i, tangent to the joint circle.
joints:
  - {p_PA: [0.15, 0.0, 0.0]}
  - {p_PA: [0.0, 0.15, 0.0]}
  - {p_PA: [-0.15, 0.0, 0.0]}
  - {p_PA: [0.0, -0.15, 0.0]}

leg:
  length: 1.043
  mass: 0.066
  com_distance: 0.599
  inertia: [1.0e-5, 0.035, 0.035]

quadrotors:
  mass: [1.2, 1.2, 1.25, 1.2]
  thrust_min: 0.5
  thrust_max: 26.0

leg_angle_limits_deg: [35, 65]
nominal_leg_angles_deg: [50, 50, 50, 50]
singularity_margin: 0.05

marker:
  family: aruco:ARUCO_MIP_36h12
  id: 0
  size: 0.109
  X_PM: {p: [0.0, 0.0, -0.01], q: [0.0, 1.0, 0.0, 0.0]}
