# ipt-node-archive on the fleet host: every node reading once, acknowledged end to end.
# Every key: ipt-node-archive --print-config.
archive:
  # SQLite file holding every reading once
  path: "node-archive.sqlite"   # relative: in the state folder (the site's IPT_STATE_DIR; the unit's WorkingDirectory)
  # acker_id of the NodeDataAck this archive sends
  acker_id: "fleet-archive"
