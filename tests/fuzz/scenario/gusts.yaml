# Hover in wind: a 1 N mean push along x and 0.5 N gusts (2 s correlation) on
# the platform; the observer follows the wind, the impedance gives way to it.
format: fpr-scenario/1
name: gusts
description: hover in gusty wind
robot: ../robots/ls2n-fpr.yaml
duration_s: 30
metrics_from_s: 2
start:
  position: [0, 0, 1.5]
wind: {mean_force: [1, 0, 0], gust_sigma_n: 0.5, gust_time_constant_s: 2}
