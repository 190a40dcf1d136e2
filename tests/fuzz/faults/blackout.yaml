format: fpr-faults/1
network: {latency_s: 0.01, blackouts: [{from_s: 6, to_s: 8}]}
