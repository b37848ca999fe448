# Every IDL file of the system; adding a type is one line here.
ipt_idl_library(ipt_idl FILES
  common.idl
  sensing.idl
  gantry.idl
  alignment.idl
  mission.idl
  node.idl
)
