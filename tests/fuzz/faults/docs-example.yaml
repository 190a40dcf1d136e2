format: fpr-faults/1
frame_drop: 0.2
camera_blackouts: [{drone: 1, from_s: 3, to_s: 3.5}]
network:
  latency_s: 0.04
  jitter_s: 0.0
  loss: 0.2
  blackouts: [{from_s: 6, to_s: 8}]
  silent: [{drone: 2, from_s: 4, to_s: 5}]
