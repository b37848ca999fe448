# Harder than the paper: the hidden receiver anywhere in the workspace, not near its centre.
name: anywhere
distal_m: 0.1975
receiver_region_m: [0.8, 0.8]
