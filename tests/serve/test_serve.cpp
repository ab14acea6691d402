// `demoseg serve` as a supervisor uses it (issue 8, item 6; docs/serve.md): the HTTP contract (loopback,
// GET only, nothing outside the run folder, never writes), and the page in Debian's headless chromium, driven
// over the DevTools protocol by web/test/drive.mjs: no JavaScript error, the labelled cloud on the screenshot,
// the progress the run's JSON says, the step slider, and a run followed live while demolish writes it.
// The expected values come from the run folder's own files (summary.json, the step JSONs, the PCDs), never
// from what the page printed before.
#include <httplib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "../child_process.hpp"
#include "demoseg/io/plot.hpp"
#include "demoseg/io/png.hpp"

namespace fs = std::filesystem;
using demoseg::test::Child;
using nlohmann::json;

namespace {
const std::string kTool = DEMOSEG_TOOL;
const std::string kWeb = DEMOSEG_SOURCE_DIR "/web";
const fs::path kScratch = fs::path(DEMOSEG_BINARY_DIR) / "serve-scratch";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int run(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// What the browser test needs beyond the build: chromium, node, and web/node_modules (npm ci).
std::string browserMissing() {
  if (run("command -v chromium >/dev/null 2>&1") != 0) return "no chromium (apt-get install chromium)";
  if (run("command -v node >/dev/null 2>&1") != 0) return "no node";
  if (!fs::exists(kWeb + "/node_modules/ws/package.json")) return "no web/node_modules/ws (npm ci in web/)";
  return "";
}

// The tool binary's identity: a run it made is reused only by the same binary.
std::string toolStamp() {
  std::error_code ec;
  const auto t = fs::last_write_time(kTool, ec).time_since_epoch().count();
  return std::to_string(fs::file_size(kTool, ec)) + " " + std::to_string(t) + "\n";
}

// A finished demolish run (seed 1), made once for the cases that read one. ctest runs each case in its own
// process, so the run is kept with the stamp of the binary that made it (under ASan it takes minutes).
const fs::path& finishedRun() {
  static const fs::path dir = [] {
    const fs::path d = kScratch / "run-seed1";
    if (fs::exists(d / "summary.json") && slurp(d / "made-by.txt") == toolStamp()) return d;
    fs::remove_all(d);
    fs::create_directories(kScratch);
    const int rc = run(kTool + " demolish --seed 1 --out " + d.string() + " --quiet > " + (kScratch / "demolish1.log").string() + " 2>&1");
    if (rc != 0) throw std::runtime_error("demolish --seed 1 failed (" + std::to_string(rc) + "): " + slurp(kScratch / "demolish1.log"));
    std::ofstream(d / "made-by.txt") << toolStamp();
    return d;
  }();
  return dir;
}

// `demoseg serve DIR --port 0` and the port it printed.
struct Server {
  std::unique_ptr<Child> child;
  int port = 0;
  Server(const fs::path& dir, const std::string& log, std::vector<std::string> extra = {}) {
    // The child truncates its log only once it runs: an old log's port must not be read meanwhile.
    fs::remove(log);
    std::vector<std::string> argv{kTool, "serve", dir.string(), "--port", "0"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    child = std::make_unique<Child>(argv, log);
    const std::regex re(R"(serve: http://127\.0\.0\.1:(\d+)/)");
    for (int i = 0; i < 200 && port == 0; ++i) {
      std::smatch m;
      const std::string out = child->output();
      if (std::regex_search(out, m, re)) port = std::stoi(m[1]);
      else std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (!child->running()) break;
    }
    if (port == 0) throw std::runtime_error("demoseg serve did not start: " + child->output());
  }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(10, 0);
    return c;
  }
};

// Every file of the folder with its size and modification time: "never writes" means this does not change.
std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> listing(const fs::path& dir) {
  std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> m;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) m[e.path().string()] = {e.file_size(), e.last_write_time()};
  }
  return m;
}

// The points and the label counts of a scene PCD (binary, x y z label, 13 bytes a point).
std::map<int, int> pcdLabelCounts(const fs::path& p, int* points) {
  const std::string s = slurp(p);
  const auto data = s.find("DATA binary\n");
  REQUIRE(data != std::string::npos);
  std::smatch m;
  const std::string head = s.substr(0, data);
  REQUIRE(std::regex_search(head, m, std::regex(R"(POINTS (\d+))")));
  *points = std::stoi(m[1]);
  REQUIRE(s.size() == data + 12 + std::size_t(*points) * 13);
  std::map<int, int> counts;
  for (int i = 0; i < *points; ++i) ++counts[static_cast<unsigned char>(s[data + 12 + 13 * std::size_t(i) + 12])];
  return counts;
}

json drive(int port, const std::string& query, const fs::path& shot, const std::string& until_state,
           const std::string& until_step, int timeout_ms) {
  const fs::path out = shot.string() + ".json";
  std::string cmd = "node " + kWeb + "/test/drive.mjs --url 'http://127.0.0.1:" + std::to_string(port) + "/" + query +
                    "' --out " + shot.string() + " --timeout-ms " + std::to_string(timeout_ms);
  if (!until_state.empty()) cmd += " --until-state " + until_state;
  if (!until_step.empty()) cmd += " --until-step " + until_step;
  const int rc = run(cmd + " > " + out.string() + " 2> " + out.string() + ".err");
  INFO("drive.mjs: " << slurp(out) << slurp(out.string() + ".err"));
  REQUIRE(rc == 0);
  return json::parse(slurp(out));
}

// The page ran clean: no exception, no console error, nothing failed to load, nothing the page itself caught.
void requireNoErrors(const json& r) {
  INFO(r.dump(1));
  CHECK(r["exceptions"].empty());
  CHECK(r["console_errors"].empty());
  CHECK(r["failed_loads"].empty());
  CHECK(r["status"]["page_errors"].empty());
  CHECK(r["status"]["errors"] == "0");
}

std::string percent(double p) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f %%", 100 * p);
  return b;
}
}  // namespace

TEST_CASE("HTTP contract: loopback only, GET only, the run folder and the page's files only, never writes",
          "[serve]") {
  const fs::path& dir = finishedRun();
  // A link inside the run folder that leads out of it: it must not be followed.
  fs::remove(dir / "escape.txt");
  fs::create_symlink(fs::path(DEMOSEG_SOURCE_DIR) / "CMakeLists.txt", dir / "escape.txt");
  const auto before = listing(dir);
  Server s(dir, (kScratch / "serve-contract.log").string(), {"--quiet"});
  auto c = s.client();

  // Bound to loopback: /proc/net/tcp lists the listening socket at 127.0.0.1 (0100007F), nowhere else.
  {
    char hex[8];
    std::snprintf(hex, sizeof hex, "%04X", s.port);
    const std::string tcp = slurp("/proc/net/tcp") + slurp("/proc/net/tcp6");
    int listening = 0, loopback = 0;
    std::istringstream lines(tcp);
    for (std::string line; std::getline(lines, line);) {
      std::istringstream f(line);
      std::string sl, local, remote, st;
      f >> sl >> local >> remote >> st;
      if (st == "0A" && local.size() > 5 && local.substr(local.size() - 4) == hex) {
        ++listening;
        if (local.rfind("0100007F:", 0) == 0) ++loopback;
      }
    }
    CHECK(listening == 1);
    CHECK(loopback == 1);
  }

  auto page = c.Get("/");
  REQUIRE(page);
  CHECK(page->status == 200);
  CHECK(page->get_header_value("Content-Type").rfind("text/html", 0) == 0);
  CHECK(page->body.find("/vendor/three/build/three.module.js") != std::string::npos);  // local, no CDN
  CHECK(page->body.find("https://") == std::string::npos);
  auto three = c.Get("/vendor/three/build/three.module.js");
  REQUIRE(three);
  CHECK(three->status == 200);
  CHECK(three->body == slurp(kWeb + "/node_modules/three/build/three.module.js"));
  auto summary = c.Get("/run/summary.json");
  REQUIRE(summary);
  CHECK(summary->status == 200);
  CHECK(summary->body == slurp(dir / "summary.json"));
  CHECK(summary->get_header_value("Cache-Control") == "no-store");  // a live run rewrites its files

  auto api = c.Get("/api/run");
  REQUIRE(api);
  const json idx = json::parse(api->body);
  const json log = json::parse(slurp(dir / "log.json"));
  CHECK(idx["finished"] == true);
  CHECK(idx["steps"].size() == log["steps"].size());
  CHECK(idx["summary"] == json::parse(slurp(dir / "summary.json")));
  CHECK(idx["final"] == "final.json");

  // Out of bounds, in every spelling the server sees after decoding: 404, never the file.
  for (const std::string path :
       {"/run/../CMakeLists.txt", "/run/steps/../../CMakeLists.txt", "/run/%2e%2e/CMakeLists.txt",
        "/run/..%2fCMakeLists.txt", "/run/escape.txt", "/vendor/three/../package.json", "/vendor/three/package.json",
        "/../CMakeLists.txt", "/run//etc/passwd", "/run/nonexistent.json", "/run/steps"}) {
    auto r = c.Get(path.c_str());
    INFO(path);
    REQUIRE(r);
    CHECK(r->status == 404);
    CHECK(r->body.find("cmake_minimum_required") == std::string::npos);
  }
  // Read-only.
  for (const char* method : {"POST", "PUT", "DELETE", "PATCH"}) {
    httplib::Request req;
    req.method = method;
    req.path = "/run/summary.json";
    req.body = "{}";
    req.set_header("Content-Type", "application/json");
    auto r = c.send(req);
    INFO(method);
    REQUIRE(r);
    CHECK(r->status == 405);
  }
  CHECK(listing(dir) == before);
  s.child->stop();
  fs::remove(dir / "escape.txt");
}

TEST_CASE("bad input: a missing folder, a port out of range, a page without three.js", "[serve]") {
  fs::create_directories(kScratch);
  const std::string err = (kScratch / "bad.err").string();
  CHECK(run(kTool + " serve /nonexistent/run --port 0 2> " + err) != 0);
  CHECK(slurp(err).find("/nonexistent/run: not a folder") != std::string::npos);
  CHECK(run(kTool + " serve " + kScratch.string() + " --port 70000 2> " + err) != 0);
  CHECK(slurp(err).find("--port: 70000") != std::string::npos);
  const fs::path bare = kScratch / "bare-web";
  fs::create_directories(bare);
  std::ofstream(bare / "index.html") << "<html></html>\n";
  CHECK(run(kTool + " serve " + kScratch.string() + " --port 0 --web-root " + bare.string() + " 2> " + err) != 0);
  CHECK(slurp(err).find("three.module.js: three.js is missing") != std::string::npos);
}

TEST_CASE("headless chromium: the finished run's labelled cloud, its progress, and a step from the slider",
          "[serve][browser]") {
  if (const std::string why = browserMissing(); !why.empty()) {
    WARN("skipped: " << why);
    std::exit(77);
  }
  const fs::path& dir = finishedRun();
  Server s(dir, (kScratch / "serve-browser.log").string(), {"--quiet"});
  const json summary = json::parse(slurp(dir / "summary.json"));

  SECTION("the final view") {
    const fs::path shot = kScratch / "final-view.png";
    const json r = drive(s.port, "", shot, "finished", "final", 90000);
    requireNoErrors(r);
    const json& st = r["status"];
    REQUIRE(st["step"] == "final");
    // The progress shown is the run's: the same number, and the text says it to a tenth of a per cent.
    CHECK(std::stod(st["progress"].get<std::string>()) == Approx(summary["progress"].get<double>()).epsilon(1e-12));
    CHECK(st["progress_text"] == percent(summary["progress"].get<double>()));
    int points = 0;
    const auto counts = pcdLabelCounts(dir / "final.pcd", &points);
    CHECK(st["points"] == std::to_string(points));
    const json shown = json::parse(st["counts"].get<std::string>());
    for (const auto& [label, n] : counts) CHECK(shown[std::to_string(label)] == n);

    // The screenshot: the 3D view (left of the 340 px panel) shows the wall's points and the obstacles',
    // in their label colours (three.js gives sRGB colours back as given; a few levels for blending).
    const demoseg::RgbImage img = demoseg::io::readPngRgb(shot.string());
    REQUIRE(img.width == 1280);
    REQUIRE(img.height == 800);
    const auto near = [](const std::array<int, 3>& a, const std::array<int, 3>& b) {
      return std::abs(a[0] - b[0]) <= 10 && std::abs(a[1] - b[1]) <= 10 && std::abs(a[2] - b[2]) <= 10;
    };
    long wall = 0, obstacle = 0, demolished = 0, area = 0;
    for (int v = 0; v < img.height; ++v) {
      for (int u = 0; u < img.width - 340; ++u, ++area) {
        const auto p = demoseg::io::getPixel(img, u, v);
        const std::array<int, 3> c{p.r, p.g, p.b};
        wall += near(c, {0xc9, 0xa2, 0x7e});
        obstacle += near(c, {0x32, 0xd0, 0x4a});
        demolished += near(c, {0xe6, 0x3c, 0x32});
      }
    }
    INFO("wall px " << wall << ", obstacle px " << obstacle << ", demolished px " << demolished << " of " << area);
    // Each label's colour where its points are. A blank or black canvas, an unlabelled (one-colour) cloud or
    // a cloud out of view gives none of a label's exact colour, so each must cover a patch of the view. Seed 1
    // ends with every free brick down and its last pose dead-reckoned (labelled by the wall plane): about
    // 10.6k wall, 7.4k demolished and 0.5k obstacle pixels at 1280x800 (the fitted tubes, drawn over their
    // points, hide most obstacle points); the floors are a quarter or less of that.
    CHECK(wall > area / 300);
    CHECK(obstacle > area / 6000);
    CHECK(demolished > area / 800);
  }
  SECTION("a step picked by the slider's parameter") {
    const json step10 = json::parse(slurp(dir / "steps/step_010.json"));
    const json r = drive(s.port, "?step=10", kScratch / "step10.png", "", "10", 90000);
    requireNoErrors(r);
    CHECK(r["status"]["step"] == "10");
    CHECK(std::stod(r["status"]["progress"].get<std::string>()) == Approx(step10["progress"].get<double>()).epsilon(1e-12));
    int points = 0;
    pcdLabelCounts(dir / "steps/step_010.pcd", &points);
    CHECK(r["status"]["points"] == std::to_string(points));
  }
}

TEST_CASE("headless chromium follows a run live while demolish writes it", "[serve][browser]") {
  if (const std::string why = browserMissing(); !why.empty()) {
    WARN("skipped: " << why);
    std::exit(77);
  }
  // A wall of 7 by 7 bricks (26 pushes): enough steps to watch, and a quarter of the mock-up's time under ASan.
  const fs::path dir = kScratch / "live-small-seed2";
  fs::remove_all(dir);
  fs::create_directories(dir);
  Server s(dir, (kScratch / "serve-live.log").string());
  // The browser first, on an empty folder; demolish once it watches.
  const fs::path shot = kScratch / "live.png";
  const fs::path out = shot.string() + ".json";
  Child browser({"node", kWeb + "/test/drive.mjs", "--url", "http://127.0.0.1:" + std::to_string(s.port) + "/?poll=250",
                 "--out", shot.string(), "--until-state", "finished", "--until-step", "final", "--timeout-ms", "400000"},
                out.string());
  // The page is up once it has polled the index (three.js and WebGL take a few seconds to start).
  for (int i = 0; i < 1200 && s.child->output().find("a page polls /api/run") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  REQUIRE(s.child->output().find("a page polls /api/run") != std::string::npos);
  std::this_thread::sleep_for(std::chrono::seconds(1));  // and drawn the "empty" state
  REQUIRE(browser.running());
  Child demolish({kTool, "demolish", "--seed", "2", "--wall-width", "0.49", "--wall-height", "0.315", "--out", dir.string(),
                 "--quiet"},
                (kScratch / "demolish2.log").string());
  for (int i = 0; i < 4000 && demolish.running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  REQUIRE_FALSE(demolish.running());
  REQUIRE(WIFEXITED(demolish.status()));
  REQUIRE(WEXITSTATUS(demolish.status()) == 0);
  for (int i = 0; i < 900 && browser.running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  REQUIRE_FALSE(browser.running());
  const std::string text = browser.output();
  const json r = json::parse(text.substr(text.rfind("{\"url\"")));
  requireNoErrors(r);
  // While it ran, the page showed it growing: "empty" first, then several steps in order while "live", then
  // the end, with the run's own progress.
  std::vector<int> live_steps;
  std::vector<std::string> states;
  for (const json& h : r["history"]) {
    const std::string state = h["state"];
    if (states.empty() || states.back() != state) states.push_back(state);
    if (state == "live") live_steps.push_back(h["steps"]);
  }
  INFO(r["history"].dump());
  CHECK(std::find(states.begin(), states.end(), "empty") != states.end());
  REQUIRE(states.back() == "finished");
  CHECK(std::is_sorted(live_steps.begin(), live_steps.end()));
  CHECK(std::set<int>(live_steps.begin(), live_steps.end()).size() >= 3);
  const json summary = json::parse(slurp(dir / "summary.json"));
  CHECK(r["status"]["step"] == "final");
  CHECK(std::stod(r["status"]["progress"].get<std::string>()) == Approx(summary["progress"].get<double>()).epsilon(1e-12));
  CHECK(r["status"]["steps"] == std::to_string(json::parse(slurp(dir / "log.json"))["steps"].size()));
}
