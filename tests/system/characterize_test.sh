#!/usr/bin/env bash
# The characterisation mission (Section 3.1): align, sweep the gantry along x through the peak with
# a settled reading at each point, fit an empirical model file with the physics library.
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
sys_init characterize "$3"
sys_launch "$SYS_ROOT/deploy/sim-local.yaml" --arg mission=--set --arg mission=characterize.step_m=0.03 \
  --arg mission=--set --arg mission=characterize.repeats=1 --arg mission=--set --arg mission=characterize.distal_m=0.2
sys_mission characterize --output "$SYS_TMP/fitted.yaml" --timeout 150
sys_check "mission DONE ($(json_str phase): $(json_str error_text))" [ "$(json_str phase)" = DONE ]
sys_check "result counts the sweep points: '$(json_str result)'" contains "$(json_str result)" "characterized"
sys_check "model file written" grep -q "format: ipt-empirical-model/1" "$SYS_TMP/fitted.yaml"
sys_check "one plane at the rig's h" grep -q "distal_m: 0.2$" "$SYS_TMP/fitted.yaml"
# The fitted peak current matches the shipped model's plane at 0.20 m within 5 %.
peak() { awk '/distal_m: 0.2$/{f=1} f&&/current:/{gsub(/[{},]/," "); for(i=1;i<=NF;i++){v[$i]=$(i+1)}; print v["a0:"]+v["a1:"]*cos(v["b1:"])+v["a2:"]*cos(v["b2:"]); exit}' "$1"; }
p_fit=$(peak "$SYS_TMP/fitted.yaml"); p_ref=$(peak "$SYS_ROOT/components/physics/data/empirical_default.yaml")
sys_check "fitted peak I_in $p_fit A vs shipped model $p_ref A (within 5 %)" \
  awk -v a="$p_fit" -v b="$p_ref" 'BEGIN{d=(a-b)/b; if(d<0)d=-d; exit !(a>0 && d<0.05)}'
sys_finish
