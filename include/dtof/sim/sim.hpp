#pragma once
// The simulator: scenes with analytic geometry and motion, a pinhole camera,
// a two-bucket sensor with noise, and the renderer that produces captures
// through any sensor layout policy, with a rig's hidden physics (rig.hpp).
// Core dependencies only.
// Not included here: write.hpp (the capture-folder writer; needs dtof::io).
// Not included here: sequence.hpp (simulated sequence folders; needs dtof::io).
// Not included here: layout_comparison.hpp (layouts compared on one scene; runs the pipeline).
#include "albedo.hpp"
#include "camera.hpp"
#include "geometry.hpp"
#include "objects.hpp"
#include "plans.hpp"
#include "presets.hpp"
#include "random.hpp"
#include "render.hpp"
#include "rig.hpp"
#include "scene.hpp"
#include "scenes.hpp"
#include "sensor.hpp"
#include "trajectory.hpp"
