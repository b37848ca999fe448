# h unknown: the receiver's distal separation is drawn per trial in 16-30 cm and every filter's
# prior on h covers that range (the 2D paper filters assume its middle, 23 cm).
name: unknown_h
distal_range_m: [0.16, 0.30]
signal: current
