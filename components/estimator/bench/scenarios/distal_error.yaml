# The filters believe the receiver is 2 cm further away than it is (their model is read at
# h + 2 cm).
name: distal_error
distal_m: 0.1975
model:
  distal_error_m: 0.02
