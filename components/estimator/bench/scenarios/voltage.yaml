# The receiver's rectified voltage as the signal (mobile-receiver perception, Section 4.1).
name: voltage
distal_m: 0.1975
signal: voltage
