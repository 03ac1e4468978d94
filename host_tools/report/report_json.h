// report.json (CONVENTIONS §6) as a C++ value, its writer and reader.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace starcal_report {

struct CameraBlock {
    double cx = 0, cy = 0, x0_px = 0, y0_px = 0, f_mm = 0, q1 = 0, q2 = 0, p1 = 0, p2 = 0;
};

struct SigmaBlock {
    double cx = 0, cy = 0, f_mm = 0, q1 = 0, q2 = 0, p1 = 0, p2 = 0;
};

struct CalibReport {
    std::string method;  // acfcm, acfcm-plain, iaicm, lab, ba
    std::string status;  // converged, max_iterations, diverged, failed
    CameraBlock camera;
    SigmaBlock sigma;
    std::array<double, 4> mounting_q_sg{1, 0, 0, 0};
    std::array<double, 3> mounting_sigma_rad{0, 0, 0};
    std::string mounting_mode;  // fixed, estimate, prior
    std::array<double, 2> residual_rms_px{0, 0};
    long stars_used = 0;
    long frames_used = 0;
    long iterations = 0;
    bool accepted = false;
    std::vector<std::string> flags;
    std::vector<std::string> reasons;
    std::vector<std::string> correlation_names;
    std::vector<std::vector<double>> correlation;
    double condition_number = 0;
    // Added fields (CONVENTIONS §6 allows additions).
    CameraBlock initial_camera;
    std::array<double, 2> initial_residual_rms_px{0, 0};
    std::array<double, 3> mounting_euler_deg{0, 0, 0};
    double sigma_scale = 1.0;  // sigma-hat: residual-based scale of the covariance
    // Gyro-noise-aware ACF (issue #11): written as "gyro_consistency" when set.
    bool has_gyro_consistency = false;
    double residual_chi2_dof = 0;
    double increment_chi2_dof = 0;
    bool gyro_noise_mismatch = false;
};

// Writes with %.17g-exact doubles; throws std::runtime_error on I/O failure.
void write_report(const std::string &path, const CalibReport &r);
// Reads a report written by write_report or any tool following §6 (unknown fields
// ignored); throws std::runtime_error naming the file and the missing/invalid field.
CalibReport read_report(const std::string &path);

}  // namespace starcal_report
