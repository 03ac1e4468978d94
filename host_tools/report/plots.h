// PNG plots for calibration reports (OpenCV drawing). Each plot has axes with units and
// a title. All functions throw std::runtime_error if the file cannot be written.
#pragma once

#include <string>
#include <vector>

namespace starcal_report {

struct ResidualVector {
    double u_px, v_px;    // where on the detector
    double du_px, dv_px;  // measured - predicted
};

// The paper's Fig. 5: residual vectors over the detector, before and after calibration,
// side by side, arrows magnified by `gain` (chosen automatically when <= 0).
void plot_residual_maps(const std::string &path, const std::vector<ResidualVector> &before,
                        const std::vector<ResidualVector> &after, int width_px, int height_px,
                        double gain = 0.0);

struct Point2 {
    double u_px, v_px;
};

// The paper's Fig. 4 / Fig. 7: star images of one frame against the correlated frame.
void plot_coverage(const std::string &path, const std::vector<Point2> &single_frame,
                   const std::vector<Point2> &correlated, int width_px, int height_px);

// Histograms of the u and v residuals [px] with their RMS.
void plot_residual_histograms(const std::string &path, const std::vector<double> &du_px,
                              const std::vector<double> &dv_px);

// Correlation matrix of the estimated parameters as a labelled heat map.
void plot_correlation(const std::string &path, const std::vector<std::string> &names,
                      const std::vector<std::vector<double>> &corr);

}  // namespace starcal_report
