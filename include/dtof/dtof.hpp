#pragma once
// Umbrella header of the dtof core: frequency plans, signal models, the exact
// correlation and forward model, and the estimators. Needs Eigen and xsimd
// only. I/O (dtof/io/...) and the simulator (dtof/sim/...) are included
// separately.
#include "core/capture.hpp"
#include "core/constants.hpp"
#include "core/correlation.hpp"
#include "core/error.hpp"
#include "core/maps.hpp"
#include "core/orthogonality.hpp"
#include "core/plan.hpp"
#include "core/reason.hpp"
#include "core/signal.hpp"
#include "core/units.hpp"
#include "estimate/crlb.hpp"
#include "estimate/fit.hpp"
#include "estimate/phase.hpp"
#include "estimate/pixel_model.hpp"
#include "estimate/quadrature.hpp"
#include "estimate/ratio.hpp"
#include "estimate/uncertainty.hpp"
#include "estimate/velocity3d.hpp"
#include "model/forward.hpp"
#include "model/paper.hpp"
