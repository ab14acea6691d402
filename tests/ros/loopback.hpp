#pragma once
// The loopback ROS graph of the ROS tests: a private rosmaster on 127.0.0.1 and a free port, and child
// processes (demoseg_node) that talk only to it. Everything started here is stopped by RAII, and dies with
// the test process as well (PR_SET_PDEATHSIG), so a test killed by ctest's timeout leaves nothing running.
#include "../child_process.hpp"

#include <cstdlib>
#include <memory>
#include <string>

namespace demoseg::test {

/// rosmaster --core on 127.0.0.1:<free port>; sets ROS_MASTER_URI and ROS_IP in this process's environment
/// (before ros::init) so that this process and its children use it and nothing else.
class LoopbackMaster {
 public:
  LoopbackMaster(const std::string& rosmaster, const std::string& log_dir) {
    port_ = freeLoopbackPort();
    uri_ = "http://127.0.0.1:" + std::to_string(port_);
    ::setenv("ROS_MASTER_URI", uri_.c_str(), 1);
    ::setenv("ROS_IP", "127.0.0.1", 1);
    ::unsetenv("ROS_HOSTNAME");
    ::setenv("ROS_LOG_DIR", log_dir.c_str(), 1);
    ::setenv("ROS_HOME", log_dir.c_str(), 1);
    master_ = std::make_unique<Child>(std::vector<std::string>{rosmaster, "--core", "-p", std::to_string(port_)},
                                      log_dir + "/rosmaster.log");
    for (int i = 0; i < 200 && !portAccepts(port_); ++i) {
      if (!master_->running()) throw std::runtime_error("rosmaster exited: " + master_->output());
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (!portAccepts(port_)) throw std::runtime_error("rosmaster did not open port " + std::to_string(port_) + " in 10 s");
  }
  const std::string& uri() const { return uri_; }
  void stop() { master_->stop(); }
  bool running() { return master_->running(); }

 private:
  int port_ = 0;
  std::string uri_;
  std::unique_ptr<Child> master_;
};

}  // namespace demoseg::test
