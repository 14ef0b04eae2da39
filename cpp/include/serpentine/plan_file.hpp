#pragma once
// The plan file (format "serpentine-plan", version 1): its format (plan_format.hpp), reader
// (plan_reader.hpp) and writer (plan_writer.hpp).

#include "serpentine/plan_format.hpp"
#include "serpentine/plan_reader.hpp"
#include "serpentine/plan_writer.hpp"
