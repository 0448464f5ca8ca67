#pragma once
// The SIMD pixel kernels: header-only per instruction set (pixel_kernels.hpp),
// run-time dispatched across instruction sets (dispatch.hpp; its definitions
// are in dtof::kernels_dispatch), and their scalar double reference.
#include "dispatch.hpp"
#include "maps.hpp"
#include "pixel_kernels.hpp"
#include "plan_constants.hpp"
#include "reason.hpp"
#include "reference.hpp"
#include "row_pool.hpp"
