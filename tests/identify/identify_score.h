// Scoring of `starcal identify` output against simulation truth (host tests and the
// benchmark). Independent of lib/: the reference attitude is Davenport's q-method solved
// with Eigen from the truth identities and the same (uncalibrated) sensor.json camera.
#pragma once

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "io/dataset.h"

namespace idscore {

// Catalogue dump (catalog_gen --dump-csv): hip,ra_rad,dec_rad,hp_mag,flags,members.
struct Entry {
    Eigen::Vector3d u;
    std::set<uint32_t> members;
};

inline std::map<uint32_t, Entry> read_dump(const std::string &path)
{
    std::map<uint32_t, Entry> out;
    std::ifstream f(path);
    std::string line;
    std::getline(f, line);
    while (std::getline(f, line)) {
        std::stringstream ss(line);
        std::string tok;
        std::vector<std::string> t;
        while (std::getline(ss, tok, ',')) t.push_back(tok);
        if (t.size() < 6) continue;
        Entry e;
        const double ra = std::stod(t[1]), de = std::stod(t[2]);
        e.u = Eigen::Vector3d(std::cos(de) * std::cos(ra), std::cos(de) * std::sin(ra),
                              std::sin(de));
        std::stringstream ms(t[5]);
        while (std::getline(ms, tok, ';')) e.members.insert(static_cast<uint32_t>(std::stoul(tok)));
        out[static_cast<uint32_t>(std::stoul(t[0]))] = e;
    }
    return out;
}

// Catalogue entry (primary hip) that contains star `hip`, or 0.
inline uint32_t entry_of(const std::map<uint32_t, Entry> &cat,
                         const std::map<uint32_t, uint32_t> &member_to_entry, uint32_t hip)
{
    if (cat.count(hip)) return hip;
    auto it = member_to_entry.find(hip);
    return it == member_to_entry.end() ? 0u : it->second;
}

// Direction in S of a pixel through a camera without distortion handling beyond the
// CONVENTIONS §4 pinhole (the sensor.json cameras used here have zero distortion; the
// caller checks).
inline Eigen::Vector3d pinhole(const starcal_io::SensorJson &s, double u, double v)
{
    Eigen::Vector3d d((u - s.camera.cx) * s.pitch_mm[0], (v - s.camera.cy) * s.pitch_mm[1],
                      s.camera.f_mm);
    return d.normalized();
}

// Davenport q-method (Markley & Crassidis 2014, §5.3) with Eigen: returns q_SI (w,x,y,z)
// for R(q) = C_SI (Hamilton) and the Shuster covariance's largest sigma [rad].
inline Eigen::Vector4d qmethod(const std::vector<Eigen::Vector3d> &b,
                               const std::vector<Eigen::Vector3d> &r, double sigma_rad,
                               double *sigma_max_rad)
{
    Eigen::Matrix3d B = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
    for (size_t k = 0; k < b.size(); ++k) {
        B += b[k] * r[k].transpose();
        F += (Eigen::Matrix3d::Identity() - b[k] * b[k].transpose()) / (sigma_rad * sigma_rad);
    }
    // Maximise tr(C B^T) = q^T K q for Hamilton q = (w, v):
    // K = [[tr B, z^T], [z, B + B^T - tr B E]], z = (B32 - B23, B13 - B31, B21 - B12).
    const double s = B.trace();
    const Eigen::Vector3d z(B(2, 1) - B(1, 2), B(0, 2) - B(2, 0), B(1, 0) - B(0, 1));
    Eigen::Matrix4d K;
    K(0, 0) = s;
    K.block<1, 3>(0, 1) = z.transpose();
    K.block<3, 1>(1, 0) = z;
    K.block<3, 3>(1, 1) = B + B.transpose() - s * Eigen::Matrix3d::Identity();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(K);
    Eigen::Vector4d q = es.eigenvectors().col(3);
    if (q(0) < 0) q = -q;
    if (sigma_max_rad) {
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ef(F);
        *sigma_max_rad = 1.0 / std::sqrt(ef.eigenvalues()(0));
    }
    return q;
}

inline double q_angle(const Eigen::Vector4d &a, const Eigen::Vector4d &b)
{
    // |a . b| = cos(angle/2); use the robust atan2 form.
    const double c = std::fabs(a.dot(b));
    const double s = std::sqrt(std::max(0.0, 1.0 - c * c));
    return 2.0 * std::atan2(s, c);
}

struct Score {
    int frames = 0;
    int solved = 0;
    int correct = 0;           // solved, every spot tied right, attitude within bound
    int wrong = 0;             // solved with a wrong pair or attitude out of bound
    int wrong_pairs = 0;
    int wrong_attitude = 0;
    int identifiable = 0;      // frames with >= min_true true spots in the catalogue
    int matched_true_spots = 0;
    int true_spots = 0;
    double worst_att_ratio = 0; // max over solved frames of angle / max(1', 5 sigma)
    std::vector<std::string> notes;
};

// Scores dataset `dir` (truth in centroids.csv hip column) against the identify output in
// `out`. The attitude bound is max(1 arcmin, 5 sigma) from the q-method of the truth
// identities with the sensor.json camera and sigma = centroid_sigma_px.
inline Score score(const std::string &dir, const std::string &out,
                   const std::map<uint32_t, Entry> &cat, int min_true)
{
    std::map<uint32_t, uint32_t> member_to_entry;
    for (const auto &kv : cat)
        for (uint32_t m : kv.second.members) member_to_entry[m] = kv.first;
    const auto sensor = starcal_io::read_sensor_json(dir + "/sensor.json");
    const auto frames = starcal_io::read_frames_csv(dir + "/frames.csv");
    const auto cents = starcal_io::read_centroids_csv(dir + "/centroids.csv", frames);
    const auto atts = starcal_io::read_attitudes_csv(out + "/attitudes.csv", frames);
    const auto matches = starcal_io::read_matches_csv(out + "/matches.csv", frames);
    const double pitch = 0.5 * (sensor.pitch_mm[0] + sensor.pitch_mm[1]);
    const double sigma_rad =
        sensor.centroid_sigma_px.value_or(0.3) * pitch / sensor.camera.f_mm;
    std::map<int64_t, std::vector<const starcal_io::Centroid *>> by_frame;
    for (const auto &c : cents) by_frame[c.frame].push_back(&c);
    std::map<int64_t, std::vector<const starcal_io::Match *>> mby;
    for (const auto &m : matches) mby[m.frame].push_back(&m);
    Score sc;
    for (const auto &a : atts) {
        ++sc.frames;
        const auto &cs = by_frame[a.frame];
        std::vector<Eigen::Vector3d> b, r;
        for (const auto *c : cs) {
            const uint32_t e = c->hip ? entry_of(cat, member_to_entry, *c->hip) : 0u;
            if (e == 0) continue;
            b.push_back(pinhole(sensor, c->u_px, c->v_px));
            r.push_back(cat.at(e).u);
        }
        sc.true_spots += static_cast<int>(b.size());
        if (static_cast<int>(b.size()) >= min_true) ++sc.identifiable;
        if (a.status != "ok") continue;
        ++sc.solved;
        int bad = 0;
        for (const auto *m : mby[a.frame]) {
            uint32_t truth = 0;
            for (const auto *c : cs) {
                if (c->u_px == m->u_px && c->v_px == m->v_px) truth = c->hip.value_or(0);
            }
            const uint32_t e = truth ? entry_of(cat, member_to_entry, truth) : 0u;
            if (e != m->hip) {
                ++bad;
                char buf[160];
                std::snprintf(buf, sizeof buf, "frame %lld: spot (%.2f, %.2f) true hip %u -> %u",
                              static_cast<long long>(a.frame), m->u_px, m->v_px, truth, m->hip);
                sc.notes.push_back(buf);
            } else {
                ++sc.matched_true_spots;
            }
        }
        bool att_bad = false;
        if (b.size() >= 2 && a.q_si) {
            double sig = 0;
            const Eigen::Vector4d qref = qmethod(b, r, sigma_rad, &sig);
            const Eigen::Vector4d q((*a.q_si)[0], (*a.q_si)[1], (*a.q_si)[2], (*a.q_si)[3]);
            const double bound = std::max(M_PI / 180.0 / 60.0, 5.0 * sig);
            const double ratio = q_angle(q, qref) / bound;
            sc.worst_att_ratio = std::max(sc.worst_att_ratio, ratio);
            if (ratio > 1.0) {
                att_bad = true;
                char buf[160];
                std::snprintf(buf, sizeof buf, "frame %lld: attitude %.1f arcsec from reference "
                              "(bound %.1f)", static_cast<long long>(a.frame),
                              q_angle(q, qref) * 206264.8, bound * 206264.8);
                sc.notes.push_back(buf);
            }
        }
        if (bad) { ++sc.wrong_pairs; }
        if (att_bad) { ++sc.wrong_attitude; }
        if (bad || att_bad) ++sc.wrong; else ++sc.correct;
    }
    return sc;
}

}  // namespace idscore
