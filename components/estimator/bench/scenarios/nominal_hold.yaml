# nominal, but the filters' model holds its 0.30 m value beyond the fit range (no far-tail sweep):
# the empirical model as it was before the far-field taper, for the comparison in
# docs/results/alignment.md.
name: nominal_hold
distal_m: 0.1975
model:
  far_field_sweep_m: 0
