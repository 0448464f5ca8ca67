#pragma once
// The per-pixel estimators: ratio and quadrature closed forms, the phase, the
// model fit (the reference and the tabulated one), their uncertainty and
// Cramer-Rao bounds, the 3-D velocity field.
#include "crlb.hpp"
#include "fast_fit.hpp"
#include "fit.hpp"
#include "phase.hpp"
#include "pixel_model.hpp"
#include "quadrature.hpp"
#include "ratio.hpp"
#include "tabulated_model.hpp"
#include "uncertainty.hpp"
#include "velocity3d.hpp"
