#pragma once
// Sensor layouts: the concept, the built-in policies, run-time selection.
#include "any_layout.hpp"
#include "arrangement.hpp"
#include "checkerboard.hpp"
#include "checks.hpp"
#include "concept.hpp"
#include "demultiplex.hpp"
#include "dual_sensor.hpp"
#include "error.hpp"
#include "registry.hpp"
#include "sequential.hpp"
