// MeasurementRequest as the estimator and the mission both ask for one (idl/sensing.idl).
#pragma once

#include <cstdint>
#include <string>

#include "sensing.h"

namespace ipt::dds {

inline msg::MeasurementRequest measurement_request(const std::string& vehicle_id, std::uint64_t request_id,
                                                   bool voltage, const std::string& node_id, double x_m,
                                                   double y_m, double window_s,
                                                   std::uint64_t gantry_command_id) {
  msg::MeasurementRequest r;
  r.vehicle_id(vehicle_id);
  r.request_id(request_id);
  r.kind(voltage ? msg::SIGNAL_RECTIFIED_VOLTAGE : msg::SIGNAL_INPUT_CURRENT);
  r.node_id(node_id);
  r.pose().x_m(x_m);
  r.pose().y_m(y_m);
  r.window_s(window_s);
  r.gantry_command_id(gantry_command_id);
  return r;
}

}  // namespace ipt::dds
