// report.html in a real browser: headless Chromium (scripts/setup.sh installs it) loads the page
// from file://, WebGL through SwiftShader, and we read back the DOM (<body data-status>, the
// page's own count of console errors) and a screenshot (pixel variance over the 3D view).
// The screenshots stay under the build folder: test_artifacts/report_browser_*/.

#include <doctest/doctest.h>

#include "support/cli_runner.h"
#include "support/png_read.h"

#include <algorithm>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <regex>

using namespace cutflow;
namespace fs = std::filesystem;

namespace {

fs::path artifact_dir(const std::string& name) {
  const fs::path dir = fs::path(CUTFLOW_CLI_PATH).parent_path() / "test_artifacts" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string chromium_path() {
  FILE* p = popen("command -v chromium || command -v chromium-browser", "r");
  if (!p) return "";
  char buf[512] = {0};
  std::string out = fgets(buf, sizeof buf, p) ? buf : "";
  pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

struct BrowserRun {
  std::string dom, log;
  std::map<std::string, std::string> body;  // <body>'s attributes after the scripts ran
  test::PngImage shot;
};

// Two runs of a fresh headless Chromium: --dump-dom, then --screenshot (1400 x 1000).
BrowserRun load_in_chromium(const fs::path& html, const fs::path& dir,
                            const std::string& extra = "") {
  const std::string chromium = chromium_path();
  REQUIRE_MESSAGE(!chromium.empty(), "chromium not found (scripts/setup.sh installs it)");
  auto flags = [&](const std::string& profile) {
    return test::shell_quote(chromium) +
           " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
           " --disable-background-networking --disable-component-update --disable-sync"
           " --use-angle=swiftshader --enable-unsafe-swiftshader --enable-logging=stderr --v=0"
           " --user-data-dir=" +
           test::shell_quote((dir / profile).string()) + " " + extra;
  };
  const std::string url = test::shell_quote("file://" + fs::absolute(html).string());
  const std::string dom = (dir / "dom.html").string(), log = (dir / "chromium.log").string();
  const std::string shot = (dir / "screenshot.png").string();
  const int rc1 = std::system(("timeout 120 " + flags("profile1") + " --dump-dom " + url + " > " +
                               test::shell_quote(dom) + " 2> " + test::shell_quote(log))
                                  .c_str());
  const int rc2 = std::system(("cd " + test::shell_quote(dir.string()) + " && timeout 120 " +
                               flags("profile2") +
                               " --window-size=1400,1000 --screenshot=" + test::shell_quote(shot) +
                               " " + url + " 2>> " + test::shell_quote(log) + " > /dev/null")
                                  .c_str());
  CHECK_MESSAGE(rc1 == 0, "chromium --dump-dom failed; see ", log);
  CHECK_MESSAGE(rc2 == 0, "chromium --screenshot failed; see ", log);
  BrowserRun run;
  run.dom = test::slurp(dom);
  run.log = test::slurp(log);
  const size_t b = run.dom.find("<body");
  if (b != std::string::npos) {
    const std::string tag = run.dom.substr(b, run.dom.find('>', b) - b);
    const std::regex attr(R"re(([a-z-]+)="([^"]*)")re");
    for (auto it = std::sregex_iterator(tag.begin(), tag.end(), attr); it != std::sregex_iterator();
         ++it)
      run.body[(*it)[1]] = (*it)[2];
  }
  run.shot = test::read_png(shot);
  fs::remove_all(dir / "profile1");
  fs::remove_all(dir / "profile2");
  return run;
}

// Spot through the whole pipeline, as a user runs it: `cutflow flow spot.obj --init normals:8`.
fs::path spot_page(const fs::path& dir) {
  const std::string mesh = std::string(CUTFLOW_EXAMPLES_DATA_DIR) + "/spot.obj";
  const test::RunResult r =
      test::run_cli("flow " + test::shell_quote(mesh) + " -o " + test::shell_quote(dir.string()) +
                    " --init normals:8 --iters 5 --quiet");
  REQUIRE_MESSAGE(r.status == 0, r.err);
  REQUIRE(fs::exists(dir / "report.html"));
  return dir / "report.html";
}

// Pixel statistics of a screenshot region: variance of the grey level and the share of pixels
// that are not white or the page's grey background.
struct Ink {
  double variance = 0, share = 0;
};
Ink ink(const test::PngImage& img, int x0, int y0, int x1, int y1) {
  double sum = 0, sum2 = 0, n = 0, inked = 0;
  for (int y = std::max(0, y0); y < std::min(img.height, y1); ++y)
    for (int x = std::max(0, x0); x < std::min(img.width, x1); ++x) {
      const std::uint8_t* p = &img.rgb[3 * (static_cast<size_t>(y) * img.width + x)];
      const double g = (p[0] + p[1] + p[2]) / 3.0;
      sum += g, sum2 += g * g, n += 1;
      inked += std::max({p[0], p[1], p[2]}) - std::min({p[0], p[1], p[2]}) > 30 || g < 200;
    }
  if (n == 0) return {};
  return {sum2 / n - (sum / n) * (sum / n), inked / n};
}

}  // namespace

TEST_CASE("report.html in Chromium: spot's 3D view draws, no script error, screenshot not blank" *
          doctest::test_suite("slow")) {
  const fs::path dir = artifact_dir("report_browser_spot");
  const fs::path page = spot_page(dir);
  BrowserRun run = load_in_chromium(page, dir);
  INFO("chromium log: ", (dir / "chromium.log").string());
  CHECK(run.body["data-status"] == "ready");
  CHECK(run.body["data-console-errors"] == "0");
  CHECK(run.log.find("Uncaught") == std::string::npos);
  CHECK(std::stod(run.body.count("data-view-coverage") ? run.body["data-view-coverage"] : "0") >
        0.05);
  REQUIRE_MESSAGE(run.shot.error.empty(), run.shot.error);
  CHECK(run.shot.width == 1400);
  // The 3D view is the left half of the first row (below the 50 px header): drawn, not blank.
  const Ink view = ink(run.shot, 40, 110, 680, 540);
  CHECK(view.variance > 300);
  CHECK(view.share > 0.1);
  // The pattern on the right has its coloured panels too.
  const Ink pattern = ink(run.shot, 720, 110, 1360, 540);
  CHECK(pattern.share > 0.02);
}

TEST_CASE(
    "report.html in Chromium without WebGL: an error status, the summary and pattern still shown" *
    doctest::test_suite("slow")) {
  const fs::path dir = artifact_dir("report_browser_no_webgl");
  const fs::path page = spot_page(dir);
  BrowserRun run = load_in_chromium(page, dir, "--disable-webgl --disable-3d-apis");
  CHECK(run.body["data-status"].rfind("error: ", 0) == 0);
  CHECK(run.dom.find("3D view unavailable: ") != std::string::npos);
  CHECK(run.dom.find("id=\"summary\"") != std::string::npos);
  CHECK(run.dom.find("id=\"panel_0\"") != std::string::npos);
  REQUIRE_MESSAGE(run.shot.error.empty(), run.shot.error);
  CHECK(ink(run.shot, 720, 110, 1360, 540).share > 0.02);  // the pattern is on screen
}
