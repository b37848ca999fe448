// Moved to the shared library: ipt/common/service.hpp (target ipt_service, linked by ipt_cli).
#pragma once

#include "ipt/common/service.hpp"
