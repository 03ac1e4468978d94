// Writing a simulation result as a dataset directory (CONVENTIONS §5).
#pragma once

#include <string>

#include "sim/scenario.h"
#include "sim/simulator.h"

namespace starcal_sim {

// Creates a directory (and parents); throws std::runtime_error on failure.
void write_mkdir(const std::string &dir);

// Writes sensor.json (initial camera/mounting), frames.csv, centroids.csv (with hip),
// gyro.csv or gyro_inc.csv, table.csv (lab), truth.json (true camera, mounting,
// gyro_bias_rad_s and a `sim` block describing the scenario) and truth_attitude.csv.
void write_result(const Scenario &sc, const SimResult &res, const std::string &dir);

}  // namespace starcal_sim
