# ipt-node-archive on the fleet host: every node reading once, acknowledged end to end.
# Every key: ipt-node-archive --print-config.
archive:
  # SQLite file holding every reading once
  path: "/var/lib/ipt/node-archive.sqlite"
  # acker_id of the NodeDataAck this archive sends
  acker_id: "fleet-archive"
