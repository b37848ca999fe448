# The paper's laboratory benchmark (Section 3.4, Table 4): h = 19.75 cm known, 80 x 80 cm
# gantry, 1875 particles, transmitter current as the signal, the shipped plant (metal, diode
# drop, idle draw, sensor noise). Every key not set here takes its default; see
# `ipt-bench align --help` and scenario_schema() in bench/src/scenario.cpp for all of them.
name: nominal
distal_m: 0.1975
workspace_m: [0.8, 0.8]
particles: 1875
signal: current
