# The filters' model over-predicts every signal by 10 % (e.g. a current-sense gain error).
name: gain_error
distal_m: 0.1975
model:
  gain_error: 0.10
