# The LS2N flying parallel robot of Liu, Fantoni and Chriette (2024): a platform
# carried by three quadrotors on passive rigid legs. Format: docs/robot-file.md.
#
# Sources: "paper" = the article (section 5); "authors' config" = the public
# configuration of the authors' earlier work, quoted in docs/robot-file.md.
# Values marked ASSUMPTION are not published; measure them on your robot.
format: fpr-robot/1
name: ls2n-fpr

platform:
  mass: 0.25                              # kg, paper (the authors' config has 0.291 with marker and mounts)
  inertia: [5.427e-4, 5.427e-4, 1.0e-3]   # kg m^2 about the CoM, in P; authors' config

# Revolute joints A_i on a circle of radius 0.117 m (authors' config), 120 degrees
# apart, each axis tangent to the circle (z_P x r_i), so that theta_i is the angle
# of leg i below the platform plane.
joints:
  - {p_PA: [0.117, 0.0, 0.0], axis_P: [0.0, 1.0, 0.0]}
  - {p_PA: [-0.0585, 0.10132497224277932, 0.0], axis_P: [-0.8660254037844386, -0.5, 0.0]}
  - {p_PA: [-0.0585, -0.10132497224277932, 0.0], axis_P: [0.8660254037844386, -0.5, 0.0]}

leg:
  length: 1.043          # m, |A_i B_i|, paper
  mass: 0.066            # kg, paper
  com_distance: 0.599    # m from A_i along the leg, authors' config
  # kg m^2 about the leg's CoM, in L (x along the leg). yy = zz from the authors'
  # config; ASSUMPTION: xx (about the leg's own axis) is that of a thin tube,
  # and the authors' yy/zz are taken to be about the CoM.
  inertia: [1.0e-5, 0.035, 0.035]

quadrotors:
  mass: 1.2              # kg each, ASSUMPTION: not published (docs/robot-file.md)
  thrust_min: 0.5        # N, ASSUMPTION: idle thrust of the motors
  thrust_max: 26.0       # N, ASSUMPTION: about twice the hover thrust
  thrust_model_factor: 0.3  # PX4's THR_MDL_FAC, ASSUMPTION: set it to your autopilots' value

leg_angle_limits_deg: [35, 65]   # paper: outside this range the marker leaves the camera's view
nominal_leg_angles_deg: 50       # paper's experiments

# Smallest singular value of J below which the FKM (eq. 6) reports "singular".
# ASSUMPTION: about an eighth of its value at the nominal configuration (0.425;
# fpr-model prints it). docs/model.md explains the units.
singularity_margin: 0.05

marker:
  family: aruco:ARUCO_MIP_36h12  # paper
  id: 0
  size: 0.109                    # m, side of the black square, paper
  # Nominal marker pose under the platform, facing down (z_M = -z_P);
  # ASSUMPTION: 1 cm below the CoM. Hand-eye calibration replaces it.
  X_PM: {p: [0.0, 0.0, -0.01], q: [0.0, 1.0, 0.0, 0.0]}
