#!/bin/sh
# Fast DDS discovery server of the field deployment (fleet host). Ignores the --config/--profiles/
# --domain options ipt-launch appends; the server is configured by environment:
#   IPT_DS_ADDRESS (listen address, required), IPT_DS_PORT (11811), IPT_DS_ID (0: GUID prefix
#   44.53.00.5f.45.50.52.4f.53.49.4d.41, the one of field:ipt_participant in qos/profiles.xml).
: "${IPT_DS_ADDRESS:?set IPT_DS_ADDRESS to the fleet host address on the field network}"
exec fastdds discovery -i "${IPT_DS_ID:-0}" -l "$IPT_DS_ADDRESS" -p "${IPT_DS_PORT:-11811}"
