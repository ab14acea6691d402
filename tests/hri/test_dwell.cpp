// Dwell way-points (issue 8, item 3): synthetic sequences for the rules, the simulator's episodes for the
// figures (one way-point per dwell, none in transit, within 1 cm, acknowledgement at T +- 100 ms).
#include <catch2/catch.hpp>

#include "hri_support.hpp"

using namespace hri_test;

namespace {
// A still spot at p from t0 to t1 at 30 Hz with a small deterministic jitter (radius 3 mm).
void feedStill(hri::DwellDetector& d, double t0, double t1, const Eigen::Vector3d& p, std::vector<hri::Waypoint>* out,
               double skip_from = -1, double skip_to = -1) {
  int i = 0;
  for (double t = t0; t < t1 - 1e-9; t += 1.0 / 30.0, ++i) {
    const Eigen::Vector3d q = p + 0.003 * Eigen::Vector3d(std::sin(1.7 * i), std::cos(2.3 * i), 0);
    const bool missing = t >= skip_from && t < skip_to;
    if (auto w = d.update(t, missing ? std::nullopt : std::optional<Eigen::Vector3d>(q))) out->push_back(*w);
  }
}
}  // namespace

TEST_CASE("a dwell of T gives exactly one way-point, at T after it began, through one callback", "[hri][dwell]") {
  int calls = 0;
  hri::DwellDetector d({}, [&](const hri::Waypoint&) { ++calls; });
  std::vector<hri::Waypoint> w;
  feedStill(d, 0.0, 6.0, {0.1, 0.0, 1.5}, &w);  // 6 s still: more than two dwell times
  REQUIRE(w.size() == 1);
  CHECK(calls == 1);
  CHECK(w[0].time_s == Approx(2.5).margin(1.0 / 30));
  CHECK(w[0].dwell_start_s == Approx(0.0).margin(1e-9));
  CHECK((w[0].point - Eigen::Vector3d(0.1, 0.0, 1.5)).norm() < 0.002);
}

TEST_CASE("the spot must leave R before the next way-point can form", "[hri][dwell]") {
  hri::DwellDetector d;
  std::vector<hri::Waypoint> w;
  feedStill(d, 0.0, 3.0, {0, 0, 1.5}, &w);
  feedStill(d, 3.0, 4.0, {0.01, 0, 1.5}, &w);   // moves 1 cm: still within R of the way-point
  feedStill(d, 4.0, 7.0, {0.005, 0, 1.5}, &w);  // and stays there for another T
  CHECK(w.size() == 1);
  feedStill(d, 7.0, 10.0, {0.10, 0, 1.5}, &w);  // leaves R and dwells elsewhere
  CHECK(w.size() == 2);
}

TEST_CASE("dropouts shorter than 200 ms do not break a dwell, longer ones do", "[hri][dwell]") {
  {
    hri::DwellDetector d;
    std::vector<hri::Waypoint> w;
    feedStill(d, 0.0, 3.0, {0, 0, 1.5}, &w, 1.0, 1.0 + 5.0 / 30);  // 5 frames missing: 167 ms
    CHECK(w.size() == 1);
  }
  {
    hri::DwellDetector d;
    std::vector<hri::Waypoint> w;
    feedStill(d, 0.0, 3.0, {0, 0, 1.5}, &w, 1.0, 1.3);  // 300 ms missing: the dwell restarts after it
    CHECK(w.empty());
  }
}

TEST_CASE("a pause shorter than T and a moving spot give no way-point", "[hri][dwell]") {
  hri::DwellDetector d;
  std::vector<hri::Waypoint> w;
  feedStill(d, 0.0, 2.0, {0, 0, 1.5}, &w);
  for (int i = 0; i < 90; ++i) {  // 3 s sweeping at 10 cm/s
    const double t = 2.0 + i / 30.0;
    if (auto x = d.update(t, Eigen::Vector3d(0.1 * (t - 2.0), 0, 1.5))) w.push_back(*x);
  }
  CHECK(w.empty());
}

TEST_CASE("dwell parameters outside their ranges are rejected naming the field", "[hri][dwell][bad-input]") {
  hri::DwellParams p;
  p.time_s = 1.0;
  CHECK_THROWS_WITH(p.validate(), Catch::Contains("time_s must be in 2..3 s"));
  p.time_s = 2.0;
  CHECK_NOTHROW(p.validate());
  p.radius_m = 0.5;
  CHECK_THROWS_WITH(p.validate(), Catch::Contains("radius_m"));
}

TEST_CASE("exactly one way-point per dwell in at least 99 % of dwells, none in transit, each within 1 cm",
          "[hri][dwell]") {
  int dwells = 0, one = 0, transit = 0, far = 0;
  for (std::uint64_t seed : {1, 2, 3}) {
    for (int laser : {0, 1}) {
      const DwellFigures f = dwellFigures(defaultRun(seed, laser), 2.5);
      dwells += f.dwells;
      one += f.exactly_one;
      transit += f.in_transit;
      far += f.far;
      INFO("seed " << seed << " laser " << laser << ": worst error " << f.worst_error_m * 1e3 << " mm");
      CHECK(f.worst_error_m <= 0.01);
    }
  }
  INFO(one << " of " << dwells << " dwells with exactly one way-point");
  REQUIRE(dwells >= 25);
  CHECK(one >= 0.99 * dwells);
  CHECK(transit == 0);
  CHECK(far == 0);
}

TEST_CASE("the acknowledgement comes T +- 100 ms after the dwell began, for T = 2, 2.5 and 3 s", "[hri][dwell]") {
  for (double T : {2.0, 2.5, 3.0}) {
    sim::DesignationParams sp;
    sp.dwell_time_s = T;  // the supervisor waits for this T's tone
    hri::DesignatorParams hp;
    hp.dwell.time_s = T;
    int within = 0, total = 0;
    for (std::uint64_t seed : {4, 5}) {
      const Run r = runEpisode(seed, 900, sp, hp);
      const auto& dwells = r.episode->dwells();
      for (const auto& w : r.waypoints) {
        for (const auto& d : dwells) {
          if (w.time_s < d.start_s || w.time_s > d.end_s + 0.2) continue;
          ++total;
          within += std::abs(w.time_s - d.start_s - T) <= 0.1 + 1e-6;
        }
      }
      CHECK(r.callbacks == static_cast<int>(r.waypoints.size()));
    }
    INFO("T = " << T << ": " << within << " of " << total << " acknowledgements within 100 ms");
    REQUIRE(total >= 8);
    CHECK(within >= 0.95 * total);
  }
}
