#pragma once
// Forward models: the exact expected measurement of a subframe, and the
// paper's equations as printed (for comparison).
#include "forward.hpp"
#include "paper.hpp"
