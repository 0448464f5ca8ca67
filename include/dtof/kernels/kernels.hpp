#pragma once
// The SIMD pixel kernels: header-only per instruction set (pixel_kernels.hpp),
// run-time dispatched across instruction sets (dispatch.hpp; its definitions
// are in dtof::kernels_dispatch), and their scalar double reference. The
// extension points: kernel descriptors and tables (kernel.hpp), the library's
// kernel list (library_kernels.hpp), instruction sets (isa.hpp, isas.def),
// dispatchers of any list (dispatcher.hpp), synthetic frames (synthetic.hpp).
// Not included here: isa_unit.hpp (only per-instruction-set translation units, through dtof_add_isa_sources)
#include "dispatch.hpp"
#include "dispatcher.hpp"
#include "isa.hpp"
#include "kernel.hpp"
#include "library_kernels.hpp"
#include "maps.hpp"
#include "pixel_kernels.hpp"
#include "plan_constants.hpp"
#include "reason.hpp"
#include "reference.hpp"
#include "reference_pixels.hpp"
#include "row_pool.hpp"
#include "synthetic.hpp"
