# The relative-pose filter's settings (fpr-replay --config FILE), every key at
# its default: a file may give any subset. Meaning and measurements:
# docs/estimation.md; the fields of fpr::estimation::RelativePoseFilterConfig.
form: error_state                  # or paper (eq. 16-21 as published)

# Error-state form only.
estimate_gyro_bias: true
gyro_bias_random_walk: 0.03        # rad/s/sqrt(s); also follows the platform's slow rotation
initial_gyro_bias_sigma: 0.05      # rad/s
estimate_velocity: true            # v_PB_P, when the leg joint is known
use_leg_joint: true                # take the leg joint from the sequence's robot.yaml
velocity_random_walk: 0.2          # m/s^2/sqrt(s), along the tangent of B's circle (B turns on it at the leg rate)
velocity_position_random_walk: 0.0002  # m/sqrt(s), off the circle (leg flex); replaces position_random_walk with the velocity state
initial_velocity_sigma: 0.05       # m/s

# Both forms.
position_random_walk: 0.02         # m/sqrt(s)
rotation_random_walk: 0.02         # rad/sqrt(s)
measurement_position_sigma: 0.003  # m, added to the vision covariance
measurement_rotation_sigma: 0.005  # rad
outlier_position_m: 0.10           # the paper's rule
outlier_rotation_deg: 10
gate_chi2: 22.46                   # 6 degrees of freedom, 99.9 %
max_measurement_age_s: 0.3
lost_after_s: 0.5
