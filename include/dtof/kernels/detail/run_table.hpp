#pragma once
// Runs a checked job through a table of row functions (one instruction set),
// on the calling thread or a row pool. Baseline code: it only calls through
// the table's pointers.
#include "../maps.hpp"
#include "../plan_constants.hpp"
#include "../row_pool.hpp"
#include "entry.hpp"
#include "row_loop.hpp"

namespace dtof::kernels::detail {

inline void run_table(const isa_table& t, kernel_id id, bool uint16_input,
                      const plan_constants& plan, const row_job& job, const pixel_options& opt) {
    if (job.width <= 0 || job.height <= 0) return;
    const row_fn f = t.fn[static_cast<int>(id)][uint16_input ? 1 : 0][opt.require_aligned ? 1 : 0];
    const runtime_constants c = make_runtime_constants(plan);
    if (opt.pool)
        opt.pool->run(job.height, [&](int y0, int y1) { f(job, c, y0, y1); });
    else
        f(job, c, 0, job.height);
}

} // namespace dtof::kernels::detail
