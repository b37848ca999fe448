# ipt-fake-grbl: a fake GRBL 1.1 controller on a pty, the hardware stand-in for ipt-actuator's grbl
# driver in tests and the simulated mission:
#   ipt-fake-grbl --config deploy/configs/actuator-fake-grbl.yaml --link /tmp/ipt-grbl
# Machine space is [0, max_travel] mm with home at (0, 0). Every key: ipt-fake-grbl --print-config.
version: "1.1h"               # banner "Grbl <version> ['$' for help]" (default 1.1h)
banner_delay_s: 0.1           # delay between a reset and its banner; s (default 0.1)
time_scale: 10.0              # machine time runs this many times faster than the wall clock (default 1)
max_travel_x_mm: 800.0        # $130; mm (default 800)
max_travel_y_mm: 800.0        # $131; mm (default 800)
max_rate_x_mm_min: 3000.0     # $110, jogs faster are slowed to it; mm/min (default 3000)
max_rate_y_mm_min: 3000.0     # $111; mm/min (default 3000)
acceleration_mm_s2: 100.0     # $120/$121; mm/s^2 (default 100)
homing_enabled: true          # $22: boot in Alarm until $H or $X (default true)
soft_limits: true             # $20: jog beyond travel -> error:15; false: it runs into the limit -> ALARM:1 (default true)
homing_duration_s: 1.0        # machine time of a $H cycle; s (default 1)
start_x_mm: 400.0             # position at power-up; mm (default 400)
start_y_mm: 400.0             # mm (default 400)
report_wpos: false            # $10=0: report WPos + WCO instead of MPos (default false)
fs_first: false               # FS before the position field in reports (field order must not matter) (default false)
jog_start_delay_s: 0.0        # a jog reports Idle this long after its ok before moving (planner latency); s (default 0)
faults:
  error_on_jog: 0             # the Nth jog is answered error:<error_code>; 0 = never (default 0)
  error_code: 15              # (default 15: jog target exceeds machine travel)
  alarm_on_jog: 0             # the Nth jog raises ALARM:<alarm_code> half-way; 0 = never (default 0)
  alarm_code: 1               # (default 1: hard limit)
  drop_ok_on_jog: 0           # the Nth jog runs but its ok is lost; 0 = never (default 0)
  silent_after_s: -1.0        # stop answering anything after this wall time; s, -1 = never (default -1)
