// `demoseg serve DIR`: the remote supervisor's browser page for a `demoseg demolish` run folder (issue 8,
// item 6; docs/serve.md). An embedded HTTP server (cpp-httplib, from Debian) serves the page (web/), three.js
// from the npm package installed beside it (never a CDN), read-only files of the run folder, and /api/run, an
// index of the steps written so far, which the page polls to follow a run that is still going.
//
// The contract a supervisor's network relies on: loopback unless --host says otherwise; GET and HEAD only;
// nothing outside the run folder and the page's own files (a path with a ".." segment, or one that resolves
// outside through a link, is 404); the server never writes.
#include <httplib.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "demoseg/core/error.hpp"

#ifndef DEMOSEG_SOURCE_WEB_DIR
#define DEMOSEG_SOURCE_WEB_DIR ""
#endif

namespace demoseg::tool {
namespace {
namespace fs = std::filesystem;

// `rel` (already percent-decoded by the server) below `root`, or nothing: a ".." segment, a backslash or a NUL
// is refused outright, and what is left must still be inside `root` once links are resolved, and a file.
std::optional<fs::path> resolveUnder(const fs::path& root, const std::string& rel) {
  if (rel.empty() || rel.find('\0') != std::string::npos || rel.find('\\') != std::string::npos) return std::nullopt;
  std::stringstream ss(rel);
  std::string seg;
  while (std::getline(ss, seg, '/')) {
    if (seg == "..") return std::nullopt;
  }
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(root / rel, ec);
  if (ec) return std::nullopt;
  const auto [end, _] = std::mismatch(root.begin(), root.end(), p.begin(), p.end());
  if (end != root.end()) return std::nullopt;
  if (!fs::is_regular_file(p, ec)) return std::nullopt;
  return p;
}

std::string contentType(const fs::path& p) {
  const std::string e = p.extension().string();
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".js") return "text/javascript; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".json") return "application/json";
  if (e == ".png") return "image/png";
  if (e == ".md" || e == ".txt" || e == ".tum") return "text/plain; charset=utf-8";
  return "application/octet-stream";  // .pcd, .ply, .wav ...
}

bool readFile(const fs::path& p, std::string* out) {
  std::ifstream f(p, std::ios::binary);
  if (!f) return false;
  std::ostringstream ss;
  ss << f.rdbuf();
  *out = ss.str();
  return bool(f) || f.eof();
}

// The index the page polls: the steps whose JSON exists (the loop writes it last, atomically), and whether the
// run has ended (summary.json, written after the final scene).
nlohmann::json runIndex(const fs::path& dir) {
  nlohmann::json j;
  j["folder"] = dir.filename().string();
  std::vector<int> steps;
  std::error_code ec;
  for (fs::directory_iterator it(dir / "steps", ec), end; !ec && it != end; it.increment(ec)) {
    // step_NNN.json exactly: not step_NNN.json.tmp, which is still being written
    const std::string name = it->path().filename().string();
    const std::string digits = name.size() > 10 ? name.substr(5, name.size() - 10) : "";
    if (name.rfind("step_", 0) == 0 && it->path().extension() == ".json" && !digits.empty() && digits.size() <= 6 &&
        std::all_of(digits.begin(), digits.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) {
      steps.push_back(std::stoi(digits));
    }
  }
  std::sort(steps.begin(), steps.end());
  nlohmann::json list = nlohmann::json::array();
  for (int n : steps) {
    char stem[32];
    std::snprintf(stem, sizeof stem, "steps/step_%03d", n);
    nlohmann::json s = {{"step", n}, {"json", std::string(stem) + ".json"}};
    if (fs::exists(dir / (std::string(stem) + ".png"), ec)) s["png"] = std::string(stem) + ".png";
    list.push_back(s);
  }
  j["steps"] = list;
  j["final"] = fs::exists(dir / "final.json", ec) ? nlohmann::json("final.json") : nlohmann::json();
  j["final_png"] = fs::exists(dir / "final.png", ec) ? nlohmann::json("final.png") : nlohmann::json();
  j["designation"] = fs::exists(dir / "designation.json", ec) ? nlohmann::json("designation.json") : nlohmann::json();
  nlohmann::json summary;
  std::string text;
  if (readFile(dir / "summary.json", &text)) summary = nlohmann::json::parse(text, nullptr, false);
  j["finished"] = !summary.is_null() && !summary.is_discarded();
  j["summary"] = j["finished"].get<bool>() ? summary : nlohmann::json();
  return j;
}

// The page (web/) and three.js beside it: --web-root, else the installed share/demoseg/web next to the binary,
// else the source tree this binary was built from.
fs::path findWebRoot(const std::string& given) {
  std::vector<fs::path> tried;
  if (!given.empty()) {
    tried.push_back(given);
  } else {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) tried.push_back(exe.parent_path().parent_path() / "share/demoseg/web");
    if (*DEMOSEG_SOURCE_WEB_DIR) tried.push_back(DEMOSEG_SOURCE_WEB_DIR);
  }
  for (const fs::path& p : tried) {
    std::error_code ec;
    if (fs::is_regular_file(p / "index.html", ec)) {
      if (!fs::is_regular_file(p / "node_modules/three/build/three.module.js", ec)) {
        throw IoError((p / "node_modules/three/build/three.module.js").string() +
                      ": three.js is missing beside the page (run `npm ci` in web/, as scripts/install-deps.sh does)");
      }
      return fs::canonical(p);
    }
  }
  std::string list;
  for (const auto& p : tried) list += (list.empty() ? "" : ", ") + p.string();
  throw IoError("the page's files (index.html) are in none of: " + list + " (give --web-root)");
}
}  // namespace

void addServe(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("serve", "Serve a demolish run folder as a live 3D page for the remote supervisor");
  struct Options {
    std::string dir, host = "127.0.0.1", web_root;
    int port = 8080;
    bool quiet = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("DIR", o->dir, "run folder (demoseg demolish --out DIR); may still be being written")->required();
  cmd->add_option("--host", o->host, "address to bind (loopback by default; 0.0.0.0 exposes the run to the network)")
      ->capture_default_str();
  cmd->add_option("--port", o->port, "TCP port (0: any free port, printed)")->capture_default_str();
  cmd->add_option("--web-root", o->web_root, "the page's folder (default: installed share/demoseg/web, or the source's web/)");
  cmd->add_flag("--quiet", o->quiet, "do not log requests");
  cmd->callback([&run, o] {
    run = [o] {
      std::error_code ec;
      if (!fs::is_directory(o->dir, ec)) throw IoError(o->dir + ": not a folder (give a demolish run folder)");
      if (o->port < 0 || o->port > 65535) throw ParameterError("--port: " + std::to_string(o->port) + " is not 0..65535");
      const fs::path dir = fs::canonical(o->dir);
      const fs::path web = findWebRoot(o->web_root);
      const fs::path three = fs::canonical(web / "node_modules/three");

      httplib::Server svr;
      const auto sendFile = [](const std::optional<fs::path>& p, httplib::Response& res, bool live) {
        std::string body;
        if (!p || !readFile(*p, &body)) {
          res.status = 404;
          res.set_content("not found\n", "text/plain");
          return;
        }
        // A run being written changes under the same names: the page must see the new files.
        if (live) res.set_header("Cache-Control", "no-store");
        res.set_content(std::move(body), contentType(*p).c_str());
      };
      const auto page = [&, web](const httplib::Request& req, httplib::Response& res) {
        const std::string rel = req.path == "/" ? "index.html" : req.path.substr(1);
        sendFile(rel.find('/') == std::string::npos ? resolveUnder(web, rel) : std::nullopt, res, false);
      };
      svr.Get("/", page);
      svr.Get(R"(/[A-Za-z0-9_.\-]+)", page);
      // three.js: its builds and the add-ons the page imports (examples/jsm), nothing else of the package.
      svr.Get(R"(/vendor/three/((build|examples/jsm)/.+))", [&, three](const httplib::Request& req, httplib::Response& res) {
        sendFile(resolveUnder(three, req.matches[1]), res, false);
      });
      svr.Get(R"(/run/(.+))", [&, dir](const httplib::Request& req, httplib::Response& res) {
        sendFile(resolveUnder(dir, req.matches[1]), res, true);
      });
      svr.Get("/api/run", [dir](const httplib::Request&, httplib::Response& res) {
        res.set_header("Cache-Control", "no-store");
        res.set_content(runIndex(dir).dump(), "application/json");
      });
      // Read-only: every other method is refused, not "not found".
      const auto refuse = [](const httplib::Request&, httplib::Response& res) {
        res.status = 405;
        res.set_header("Allow", "GET, HEAD");
        res.set_content("demoseg serve is read-only\n", "text/plain");
      };
      svr.Post(".*", refuse);
      svr.Put(".*", refuse);
      svr.Patch(".*", refuse);
      svr.Delete(".*", refuse);
      if (!o->quiet) {
        // Polls are not logged (one a second per page), except the first: it says a page is following the run.
        auto polled = std::make_shared<std::atomic<bool>>(false);
        svr.set_logger([polled](const httplib::Request& req, const httplib::Response& res) {
          if (req.path != "/api/run") {
            std::fprintf(stderr, "serve: %s %s %d\n", req.method.c_str(), req.path.c_str(), res.status);
          } else if (!polled->exchange(true)) {
            std::fprintf(stderr, "serve: a page polls /api/run (not logged further)\n");
          }
        });
      }

      int port = o->port;
      if (port == 0) {
        port = svr.bind_to_any_port(o->host);
        if (port <= 0) throw IoError(o->host + ": cannot bind any port");
      } else if (!svr.bind_to_port(o->host, port)) {
        throw IoError(o->host + ":" + std::to_string(port) + ": cannot bind (in use, or not an address of this machine)");
      }
      if (o->host != "127.0.0.1" && o->host != "localhost" && o->host != "::1") {
        std::fprintf(stderr, "serve: warning: bound to %s: anyone who can reach it can read the run\n", o->host.c_str());
      }
      // SIGINT/SIGTERM end the server cleanly: a thread waits for them (a handler may not call stop()).
      sigset_t sigs;
      sigemptyset(&sigs);
      sigaddset(&sigs, SIGINT);
      sigaddset(&sigs, SIGTERM);
      pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
      std::thread waiter([&svr, sigs] {
        int sig = 0;
        sigwait(&sigs, &sig);
        svr.stop();
      });
      std::printf("serve: http://%s:%d/ (run folder %s, page %s)\n", o->host.c_str(), port, dir.c_str(), web.c_str());
      std::fflush(stdout);
      const bool ok = svr.listen_after_bind();
      // The waiter may still be in sigwait (the listener stopped for another reason): wake it.
      if (waiter.joinable()) {
        pthread_kill(waiter.native_handle(), SIGTERM);
        waiter.join();
      }
      if (!ok) throw IoError(o->host + ":" + std::to_string(port) + ": the server stopped with an error");
      std::printf("serve: stopped\n");
      return 0;
    };
  });
}

}  // namespace demoseg::tool
