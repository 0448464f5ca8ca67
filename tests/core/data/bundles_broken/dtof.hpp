#include "x/x.hpp"
