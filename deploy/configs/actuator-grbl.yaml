# ipt-actuator on a GRBL 1.1 controller (real USB serial, or ipt-fake-grbl's pty).
# Swapping from the sim twin is this file (or `--driver grbl`); topics and types do not change.
# Every key with range and unit: ipt-actuator --print-config. Keys not listed keep their default.
vehicle_id: "vehicle-1"       # key of GantryState / filter of GantryCommand (default vehicle-1)
driver: "grbl"                # sim | grbl (default sim)
workspace:
  x_m: 0.8                    # soft limit: MOVE_TO outside [0, x_m] is REFUSED, never clamped; m (default 0.8)
  y_m: 0.8                    # same for y; m (default 0.8)
motion:
  speed_m_s: 0.03             # feed when a command asks speed 0; m/s, sent as F mm/min (default 0.03)
  max_speed_m_s: 0.05         # faster commands are REFUSED; $110/$111 must allow it; m/s (default 0.05)
  settle_dwell_s: 0.3         # rest after the motion ends before SETTLED; s, wall time (default 0.3)
  position_tolerance_m: 0.001 # a move COMPLETES only this close to its target, else FAILED; m (default 0.001)
grbl:
  # Serial device. For ipt-fake-grbl use its --link path, e.g. /tmp/ipt-grbl (default /dev/ttyUSB0).
  port: "/dev/ttyUSB0"
  baud: 115200                # 9600..230400; ignored by a pty (default 115200)
  boot_wait_s: 2.5            # after opening, wait for the banner of the reboot that opening an Arduino (DTR) causes; s (default 2.5)
  reset_on_connect: true      # no banner within boot_wait_s (board without DTR reset): soft reset 0x18 for one (default true)
  startup: "home"             # home ($H, needs $22=1) | unlock ($X) | none; unlock/none: position unknown until HOME (default home)
  unlock_x_m: -1.0            # unlock/none: the gantry x the operator measured; needs $20=0; m, -1 = unknown (default -1)
  unlock_y_m: -1.0            # same for y; m, -1 = unknown (default -1)
  banner_timeout_s: 5.0       # no "Grbl 1.1x ['$' for help]" within this -> FAULT; s (default 5)
  reply_timeout_s: 2.0        # a line without ok/error within this is a lost reply -> FAULT; s (default 2)
  homing_timeout_s: 60.0      # $H without ok within this -> FAULT; raised to GRBL's own worst case from $$; s (default 60)
  verify_settings: true       # require $130/$131 >= workspace (mm), $110/$111 >= max speed (mm/min) (default true)
  # Advanced:
  status_period_s: 0.2        # '?' status poll period (5 Hz); s (default 0.2)
  status_timeout_s: 1.0       # an unanswered '?' older than this is a lost link -> FAULT; s (default 1)
  reconnect_period_s: 1.0     # port missing or hung up -> FAULT, then re-open it this often; s, 0 = never (default 1)
