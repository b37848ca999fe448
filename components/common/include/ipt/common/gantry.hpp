// The gantry's phases, command results and command kinds, mirrored from idl/gantry.idl once for
// every component that speaks to or about the gantry (actuator, estimator, mission). No DDS here:
// the state machines that use these are tested in explicit time without Fast DDS;
// ipt/dds/gantry_msg.hpp converts to and from the IDL enums.
#pragma once

namespace ipt::gantry {

// GantryPhase. kUnknown: position not trusted (not homed, lost, or the controller still starting).
enum class Phase { kUnknown, kSettled, kMoving, kHoming, kFault };
// GantryCommandResult: what the last command came to.
enum class CommandResult { kNone, kAccepted, kCompleted, kRefused, kFailed, kCancelled };
// GantryCommandKind.
enum class CommandKind { kMoveTo, kHome, kStop, kReset };

inline const char* to_string(Phase p) {
  switch (p) {
    case Phase::kUnknown: return "UNKNOWN";
    case Phase::kSettled: return "SETTLED";
    case Phase::kMoving: return "MOVING";
    case Phase::kHoming: return "HOMING";
    case Phase::kFault: return "FAULT";
  }
  return "?";
}

inline const char* to_string(CommandResult r) {
  switch (r) {
    case CommandResult::kNone: return "NONE";
    case CommandResult::kAccepted: return "ACCEPTED";
    case CommandResult::kCompleted: return "COMPLETED";
    case CommandResult::kRefused: return "REFUSED";
    case CommandResult::kFailed: return "FAILED";
    case CommandResult::kCancelled: return "CANCELLED";
  }
  return "?";
}

}  // namespace ipt::gantry
