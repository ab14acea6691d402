// `demoseg demolish --ros` on a loopback ROS graph (issue 10, item 3): a private rosmaster, demoseg_sim_youbot
// (the simulator as the youBot driver and the Kinect: cmd_vel integrated into odom with the simulator's
// odometry error, the arm's position commands executed state by state against the true world, clouds
// rendered from the true pose) and the tool as the robot's brain. The loop must reach the targets the same
// seed reaches without ROS (tests/autonomy's mock-up bounds), judged by the simulator's own ground truth.
// Every process is started and stopped here, with a time limit. Skips (exit 77) without rosmaster.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>

#include "loopback.hpp"

namespace fs = std::filesystem;
using namespace demoseg;

namespace {
std::string g_dir;

nlohmann::json readJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": missing");
  return nlohmann::json::parse(in);
}

// Runs `argv` to its end (or kills it after `limit_s`); returns its exit code (-1: killed).
int runToEnd(const std::vector<std::string>& argv, const std::string& log, double limit_s, double* seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  test::Child c(argv, log);
  while (c.running()) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > limit_s) {
      c.stop();
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return WIFEXITED(c.status()) ? WEXITSTATUS(c.status()) : -1;
}

std::string readText(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

double num(const nlohmann::json& j, const char* k) { return j.at(k).is_null() ? -1.0 : j.at(k).get<double>(); }
}  // namespace

TEST_CASE("demolish --ros on the simulated youBot reaches the targets of the run without ROS", "[ros][demolish]") {
  const std::string seed = "1";
  const std::string tool = DEMOSEG_TOOL;
  // Without ROS first: the reference.
  double ref_s = 0, ros_s = 0;
  const int ref_rc = runToEnd({tool, "demolish", "--seed", seed, "--no-step-views", "--quiet", "--out", g_dir + "/ref"},
                              g_dir + "/ref.log", 600, &ref_s);
  INFO(readText(g_dir + "/ref.log"));
  REQUIRE(ref_rc == 0);

  test::LoopbackMaster master(DEMOSEG_ROSMASTER, g_dir);
  // The arm at 4 rad/s (the real one is slower; only the wall-clock time changes) and clouds at 10 Hz.
  test::Child sim({DEMOSEG_SIM_YOUBOT, "__name:=demoseg_sim_youbot", "_seed:=" + seed, "_arm_speed_rad_s:=4.0",
                   "_cloud_rate_hz:=10.0"},
                  g_dir + "/sim.log");
  const int rc = runToEnd({tool, "demolish", "--ros", "--seed", seed, "--no-step-views", "--out", g_dir + "/ros"},
                          g_dir + "/ros.log", 900, &ros_s);
  const std::string sim_log = sim.output();
  sim.stop();
  const std::string tool_log = readText(g_dir + "/ros.log");
  INFO("demolish --ros (exit " << rc << ", " << ros_s << " s):\n" << tool_log << "\ndemoseg_sim_youbot:\n"
                               << sim_log.substr(sim_log.size() > 4000 ? sim_log.size() - 4000 : 0));
  REQUIRE(rc == 0);
  CHECK(tool_log.find("with the simulator's ground truth") != std::string::npos);

  const nlohmann::json a = readJson(g_dir + "/ref/summary.json"), b = readJson(g_dir + "/ros/summary.json");
  INFO("without ROS: " << a.dump() << "\nover ROS: " << b.dump());
  CHECK(b.at("status") == a.at("status"));
  // The targets of the mock-up's closed-loop test (tests/autonomy/test_demolition.cpp), met by both.
  for (const nlohmann::json* s : {&a, &b}) {
    CHECK(s->at("collisions").get<int>() == 0);
    CHECK(num(*s, "approach_true_error_m") >= 0);
    CHECK(num(*s, "approach_true_error_m") <= 0.01);
    CHECK(num(*s, "approach_true_error_deg") <= 1.0);
    CHECK(num(*s, "relocate_true_error_max_m") <= 0.01);
    CHECK(num(*s, "relocate_true_error_max_deg") <= 1.0);
    CHECK(num(*s, "progress_error_max_pp") >= 0);
    CHECK(num(*s, "progress_error_max_pp") <= 3.0);
    CHECK(num(*s, "push_area_error_median_pct") <= 5.0);
    CHECK(num(*s, "push_area_error_max_pct") <= 10.0);
    CHECK(s->at("demolished_bricks").get<int>() >= 0.95 * s->at("removable_bricks").get<int>());
  }
  // The same wall: the simulator behind ROS is the simulator of the reference run.
  CHECK(b.at("removable_bricks") == a.at("removable_bricks"));
  WARN("seed " << seed << " without ROS: " << a.at("demolished_bricks") << "/" << a.at("removable_bricks")
               << " bricks, " << a.at("steps") << " pushes, progress error max " << a.at("progress_error_max_pp")
               << " pp, " << ref_s << " s; over ROS: " << b.at("demolished_bricks") << "/" << b.at("removable_bricks")
               << " bricks, " << b.at("steps") << " pushes, progress error max " << b.at("progress_error_max_pp")
               << " pp, " << ros_s << " s");
}

TEST_CASE("over ROS a push into a walled-in tube stops the arm, and the robot reports it as a blocked motion",
          "[ros][demolish]") {
  // The mock-up with one walled-in tube nobody designated: without ROS seed 1 hits it from its 6th push on.
  // The simulated driver stops the arm where the tool met the tube; the robot sees joint_states stop short of
  // its command and reports a collision, then commands park. Every collision the simulator counts must be
  // one the robot saw, and vice versa.
  fs::create_directories(g_dir + "/walled");
  test::LoopbackMaster master(DEMOSEG_ROSMASTER, g_dir + "/walled");
  test::Child sim({DEMOSEG_SIM_YOUBOT, "__name:=demoseg_sim_youbot", "_seed:=1", "_walled_in:=1",
                   "_arm_speed_rad_s:=4.0"},
                  g_dir + "/walled/sim.log");
  double s = 0;
  const int rc = runToEnd({DEMOSEG_TOOL, "demolish", "--ros", "--seed", "1", "--max-pushes", "14", "--no-step-views",
                           "--out", g_dir + "/walled/run"},
                          g_dir + "/walled/tool.log", 600, &s);
  const std::string log = readText(g_dir + "/walled/tool.log");
  INFO(log);
  CHECK(rc == 4);  // stopped at --max-pushes
  const nlohmann::json sum = readJson(g_dir + "/walled/run/summary.json");
  CHECK(sum.at("status") == "max_pushes");
  const int collisions = sum.at("collisions").get<int>();
  CHECK(collisions >= 1);
  CHECK(sum.at("walled_in_pushes").get<int>() == collisions);
  const auto at = log.find(" blocked)");
  REQUIRE(at != std::string::npos);
  const auto from = log.rfind(' ', at - 1);
  CHECK(std::stoi(log.substr(from + 1, at - from - 1)) == collisions);
  // The loop logged each one as its step's collision.
  const nlohmann::json steps = readJson(g_dir + "/walled/run/log.json").at("steps");
  int logged = 0;
  for (const auto& st : steps) logged += st.value("collision", false) ? 1 : 0;
  CHECK(logged == collisions);
}

TEST_CASE("demolish --ros with no camera or driver on the master says what is silent and exits as a device error",
          "[ros][demolish]") {
  fs::create_directories(g_dir + "/silent");
  test::LoopbackMaster master(DEMOSEG_ROSMASTER, g_dir + "/silent");
  double s = 0;
  const int rc = runToEnd({DEMOSEG_TOOL, "demolish", "--ros", "--quiet", "--out", g_dir + "/silent/run"},
                          g_dir + "/silent/tool.log", 60, &s);
  const std::string log = readText(g_dir + "/silent/tool.log");
  INFO(log);
  CHECK(rc == 6);
  CHECK(log.find("no CameraInfo on /camera/depth_registered/camera_info") != std::string::npos);
  CHECK(s < 30);  // the 10 s wait, not a hang
  // The simulated driver refuses a parameter out of its domain by name (FATAL, exit 2).
  const int sim_rc = runToEnd({DEMOSEG_SIM_YOUBOT, "__name:=demoseg_sim_youbot", "_arm_speed_rad_s:=-1"},
                              g_dir + "/silent/sim.log", 30, &s);
  INFO(readText(g_dir + "/silent/sim.log"));
  CHECK(sim_rc == 2);
  CHECK(readText(g_dir + "/silent/sim.log").find("~arm_speed_rad_s must be > 0") != std::string::npos);
}

TEST_CASE("the youBot driver dying mid-run ends the loop with an error naming what went silent, not a hang",
          "[ros][demolish]") {
  fs::create_directories(g_dir + "/dies");
  test::LoopbackMaster master(DEMOSEG_ROSMASTER, g_dir + "/dies");
  auto sim = std::make_unique<test::Child>(
      std::vector<std::string>{DEMOSEG_SIM_YOUBOT, "__name:=demoseg_sim_youbot", "_seed:=2", "_arm_speed_rad_s:=4.0"},
      g_dir + "/dies/sim.log");
  const auto t0 = std::chrono::steady_clock::now();
  test::Child tool({DEMOSEG_TOOL, "demolish", "--ros", "--seed", "2", "--no-step-views", "--out", g_dir + "/dies/run"},
                   g_dir + "/dies/tool.log");
  // Kill the driver (SIGKILL: no goodbye) once the loop is under way: the robot is ready and has moved.
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  while (tool.running() && elapsed() < 60 && readText(g_dir + "/dies/tool.log").find("robot ready") == std::string::npos)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::this_thread::sleep_for(std::chrono::seconds(15));
  REQUIRE(tool.running());
  sim->kill();
  const double killed_at = elapsed();
  while (tool.running() && elapsed() < killed_at + 60) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const bool ended = !tool.running();
  tool.stop();
  const std::string log = readText(g_dir + "/dies/tool.log");
  INFO(log);
  REQUIRE(ended);
  CHECK(elapsed() - killed_at < 15);  // the longest wait is the snapshot's 5 s
  CHECK(WIFEXITED(tool.status()));
  CHECK(WEXITSTATUS(tool.status()) == 6);
  const bool named = log.find("odometry on /odom") != std::string::npos ||
                     log.find("no joint_states on /arm_1/joint_states") != std::string::npos ||
                     log.find("no cloud on /camera/depth_registered/points") != std::string::npos;
  CHECK(named);
  // The run folder still says what was done before the failure.
  const nlohmann::json sum = readJson(g_dir + "/dies/run/summary.json");
  CHECK(sum.at("status") == "error");
}

int main(int argc, char** argv) {
  if (!fs::exists(DEMOSEG_ROSMASTER)) {
    std::cout << "SKIPPED: rosmaster not found (" << DEMOSEG_ROSMASTER << "): install python3-rosmaster\n";
    return 77;
  }
  g_dir = (fs::temp_directory_path() / ("demoseg-ros-demolish-" + std::to_string(::getpid()))).string();
  fs::create_directories(g_dir);
  const int rc = Catch::Session().run(argc, argv);
  if (rc == 0) fs::remove_all(g_dir);
  else std::cout << "logs kept in " << g_dir << "\n";
  return rc;
}
