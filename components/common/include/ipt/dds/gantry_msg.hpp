// Conversions between ipt::gantry (no DDS) and the IDL enums of idl/gantry.idl.
#pragma once

#include "gantry.h"
#include "ipt/common/gantry.hpp"

namespace ipt::dds {

inline msg::GantryPhase to_msg(gantry::Phase p) {
  switch (p) {
    case gantry::Phase::kUnknown: return msg::GANTRY_UNKNOWN;
    case gantry::Phase::kSettled: return msg::GANTRY_SETTLED;
    case gantry::Phase::kMoving: return msg::GANTRY_MOVING;
    case gantry::Phase::kHoming: return msg::GANTRY_HOMING;
    case gantry::Phase::kFault: return msg::GANTRY_FAULT;
  }
  return msg::GANTRY_UNKNOWN;
}

inline gantry::Phase from_msg(msg::GantryPhase p) {
  switch (p) {
    case msg::GANTRY_SETTLED: return gantry::Phase::kSettled;
    case msg::GANTRY_MOVING: return gantry::Phase::kMoving;
    case msg::GANTRY_HOMING: return gantry::Phase::kHoming;
    case msg::GANTRY_FAULT: return gantry::Phase::kFault;
    case msg::GANTRY_UNKNOWN: break;
  }
  return gantry::Phase::kUnknown;
}

inline msg::GantryCommandResult to_msg(gantry::CommandResult r) {
  switch (r) {
    case gantry::CommandResult::kNone: return msg::COMMAND_NONE;
    case gantry::CommandResult::kAccepted: return msg::COMMAND_ACCEPTED;
    case gantry::CommandResult::kCompleted: return msg::COMMAND_COMPLETED;
    case gantry::CommandResult::kRefused: return msg::COMMAND_REFUSED;
    case gantry::CommandResult::kFailed: return msg::COMMAND_FAILED;
    case gantry::CommandResult::kCancelled: return msg::COMMAND_CANCELLED;
  }
  return msg::COMMAND_NONE;
}

inline gantry::CommandResult from_msg(msg::GantryCommandResult r) {
  switch (r) {
    case msg::COMMAND_ACCEPTED: return gantry::CommandResult::kAccepted;
    case msg::COMMAND_COMPLETED: return gantry::CommandResult::kCompleted;
    case msg::COMMAND_REFUSED: return gantry::CommandResult::kRefused;
    case msg::COMMAND_FAILED: return gantry::CommandResult::kFailed;
    case msg::COMMAND_CANCELLED: return gantry::CommandResult::kCancelled;
    case msg::COMMAND_NONE: break;
  }
  return gantry::CommandResult::kNone;
}

inline msg::GantryCommandKind to_msg(gantry::CommandKind k) {
  switch (k) {
    case gantry::CommandKind::kMoveTo: return msg::GANTRY_MOVE_TO;
    case gantry::CommandKind::kHome: return msg::GANTRY_HOME;
    case gantry::CommandKind::kStop: return msg::GANTRY_STOP;
    case gantry::CommandKind::kReset: return msg::GANTRY_RESET;
  }
  return msg::GANTRY_STOP;
}

inline gantry::CommandKind from_msg(msg::GantryCommandKind k) {
  switch (k) {
    case msg::GANTRY_MOVE_TO: return gantry::CommandKind::kMoveTo;
    case msg::GANTRY_HOME: return gantry::CommandKind::kHome;
    case msg::GANTRY_RESET: return gantry::CommandKind::kReset;
    case msg::GANTRY_STOP: break;
  }
  return gantry::CommandKind::kStop;
}

}  // namespace ipt::dds
