#pragma once
// Umbrella header: everything a robot stack needs from demoseg's core. Prefer the module headers in your
// own code to keep compile times down; this one is for quick starts and examples.
#include "demoseg/version.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"
#include "demoseg/io/backproject.hpp"
#include "demoseg/io/cloud_io.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/io/png.hpp"
#include "demoseg/io/trajectory.hpp"
