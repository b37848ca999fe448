# ipt-fleet-bench for ctest: full-size fleet, short run.
bench:
  warmup_s: 10
  poll_period_s: 0.1
  rss_period_s: 2
sim:
  fleet:
    vehicles: 50
    nodes: 500
    seed: 42
